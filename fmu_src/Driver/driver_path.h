/* driver_path.h -- geometry of a reference path given as a polyline, and the
 * steering laws of the Driver's path follower (pure pursuit; preview of the
 * lateral and heading errors with curvature feedforward). */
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

/* Heading of each segment k (0..n-2), unwrapped along the path (theta[k] -
 * theta[k-1] in (-pi, pi]), and the arc length of its midpoint. */
void drv_path_headings(const double *x, const double *y, const double *s, int n, double *mid,
                       double *theta);

/* Path heading at arc length sq: the segment headings (m = n - 1 of them)
 * interpolated linearly between segment midpoints, held beyond the ends.
 * *hint is a search hint. */
double drv_path_heading_at(const double *mid, const double *theta, int m, double sq, int *hint);

/* The preview steering law. */
typedef struct {
    double look_ahead;          /* distance over which the lateral error is predicted, m (> 0) */
    double wheelbase;           /* m */
    double understeer_gradient; /* road-wheel angle per lateral acceleration, rad/(m/s^2) */
    double speed;               /* m/s */
} DrvPreview;

/* Road-wheel angle from the lateral error (car left of the path positive),
 * the heading error (car heading minus path heading) and the path curvature
 * ahead (1/m, positive to the left): curvature feedforward (kinematic plus
 * understeer) and a correction that cancels the lateral error predicted
 * look_ahead ahead along a circle through it:
 *   e_p = lateral + look_ahead sin(heading_error),
 *   delta = atan(L (kappa - 2 e_p / look_ahead^2)) + K_us v^2 kappa.
 * On a straight path, for a kinematic car, the error obeys e'' + (2/d) e' +
 * (2/d^2) e = 0 in distance: damping ratio 0.71, natural frequency sqrt(2)/d
 * per metre. */
double drv_preview_steering(const DrvPreview *p, double lateral, double heading_error,
                            double curvature);

#if defined(__GNUC__)
#pragma GCC visibility pop
#endif

#endif
