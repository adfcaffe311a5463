/* driver_path.h -- geometry of a reference path given as a polyline, for the
 * Driver's pure-pursuit path follower. */
#ifndef DRIVER_PATH_H
#define DRIVER_PATH_H

#if defined(__GNUC__)
#pragma GCC visibility push(hidden)
#endif

/* Closest point on the polyline (x, y)[0..n-1] (n >= 2, arc length s[] from
 * drv_path_arclength) to (px, py).  *seg is the segment found last time (or
 * < 0 for a search of the whole path); only a window of segments around it is
 * searched, so that a path that comes back near itself is followed in order.
 * Returns the arc length of the closest point (extrapolated before the first
 * and after the last point) and writes into *lateral the signed distance,
 * positive when (px, py) lies left of the path. */
double drv_path_project(const double *x, const double *y, const double *s, int n, double px,
                        double py, int *seg, double *lateral);

/* The point of the polyline at arc length sq (extrapolated along the first
 * and the last segment outside the path).  *seg is a search hint. */
void drv_path_point(const double *x, const double *y, const double *s, int n, double sq, int *seg,
                    double *qx, double *qy);

/* s[k] = length of the polyline from point 0 to point k.  Returns the index
 * of the first zero-length segment (k: points k and k+1 coincide), or -1. */
int drv_path_arclength(const double *x, const double *y, int n, double *s);

/* Pure pursuit: road-wheel angle that takes a car at (px, py) heading yaw,
 * with wheelbase L, on a circle through the target point (tx, ty). */
double drv_pure_pursuit(double px, double py, double yaw, double tx, double ty, double L);

#if defined(__GNUC__)
#pragma GCC visibility pop
#endif

#endif
