/* driver_path.c -- see driver_path.h */
#include <math.h>
#include "driver_path.h"

#define WINDOW_BACK 3
#define WINDOW_AHEAD 200
#define M_PI_VALUE 3.14159265358979323846

int drv_path_arclength(const double *x, const double *y, int n, double *s)
{
    int k;
    s[0] = 0.0;
    for (k = 1; k < n; k++) {
        double d = hypot(x[k] - x[k - 1], y[k] - y[k - 1]);
        if (!(d > 0.0)) return k - 1;
        s[k] = s[k - 1] + d;
    }
    return -1;
}

/* Projection of p on segment k: parameter u (unclamped), distance squared
 * with u clamped to [lo, hi]. */
static double seg_project(const double *x, const double *y, int k, double px, double py, double lo,
                          double hi, double *u_out)
{
    double ex = x[k + 1] - x[k], ey = y[k + 1] - y[k];
    double u = ((px - x[k]) * ex + (py - y[k]) * ey) / (ex * ex + ey * ey);
    double dx, dy;
    if (u < lo) u = lo;
    if (u > hi) u = hi;
    dx = x[k] + u * ex - px;
    dy = y[k] + u * ey - py;
    *u_out = u;
    return dx * dx + dy * dy;
}

double drv_path_project(const double *x, const double *y, const double *s, int n, double px,
                        double py, int *seg, double *lateral)
{
    int k, k0, k1, best = 0;
    double best_d2 = HUGE_VAL, best_u = 0.0, ex, ey, len, cross;
    if (*seg < 0 || *seg > n - 2) {
        k0 = 0;
        k1 = n - 2;
    } else {
        k0 = *seg - WINDOW_BACK < 0 ? 0 : *seg - WINDOW_BACK;
        k1 = *seg + WINDOW_AHEAD > n - 2 ? n - 2 : *seg + WINDOW_AHEAD;
    }
    for (k = k0; k <= k1; k++) {
        /* the first and the last segment extend beyond the path's ends */
        double lo = k == 0 ? -HUGE_VAL : 0.0, hi = k == n - 2 ? HUGE_VAL : 1.0, u;
        double d2 = seg_project(x, y, k, px, py, lo, hi, &u);
        if (d2 < best_d2) {
            best_d2 = d2;
            best = k;
            best_u = u;
        }
    }
    *seg = best;
    ex = x[best + 1] - x[best];
    ey = y[best + 1] - y[best];
    len = hypot(ex, ey);
    cross = (ex * (py - y[best]) - ey * (px - x[best])) / len;
    *lateral = cross;
    return s[best] + best_u * len;
}

void drv_path_point(const double *x, const double *y, const double *s, int n, double sq, int *seg,
                    double *qx, double *qy)
{
    int k = (*seg < 0 || *seg > n - 2) ? 0 : *seg;
    double u;
    while (k < n - 2 && sq > s[k + 1]) k++;
    while (k > 0 && sq < s[k]) k--;
    *seg = k;
    u = (sq - s[k]) / (s[k + 1] - s[k]);
    *qx = x[k] + u * (x[k + 1] - x[k]);
    *qy = y[k] + u * (y[k + 1] - y[k]);
}

double drv_pure_pursuit(double px, double py, double yaw, double tx, double ty, double L)
{
    double dx = tx - px, dy = ty - py;
    double lx = cos(yaw) * dx + sin(yaw) * dy;
    double ly = -sin(yaw) * dx + cos(yaw) * dy;
    double d2 = lx * lx + ly * ly;
    if (!(d2 > 1e-12)) return 0.0;
    return atan(2.0 * L * ly / d2);
}

void drv_path_headings(const double *x, const double *y, const double *s, int n, double *mid,
                       double *theta)
{
    int k;
    for (k = 0; k < n - 1; k++) {
        double a = atan2(y[k + 1] - y[k], x[k + 1] - x[k]);
        if (k > 0) a = theta[k - 1] + remainder(a - theta[k - 1], 2.0 * M_PI_VALUE);
        theta[k] = a;
        mid[k] = 0.5 * (s[k] + s[k + 1]);
    }
}

double drv_path_heading_at(const double *mid, const double *theta, int m, double sq, int *hint)
{
    int k = (*hint < 0 || *hint > m - 2) ? 0 : *hint;
    double u;
    if (m < 2 || sq <= mid[0]) return theta[0];
    if (sq >= mid[m - 1]) return theta[m - 1];
    while (k < m - 2 && sq > mid[k + 1]) k++;
    while (k > 0 && sq < mid[k]) k--;
    *hint = k;
    u = (sq - mid[k]) / (mid[k + 1] - mid[k]);
    return theta[k] + u * (theta[k + 1] - theta[k]);
}

double drv_preview_steering(const DrvPreview *p, double lateral, double heading_error,
                            double curvature)
{
    double d = p->look_ahead;
    double predicted = lateral + d * sin(heading_error);
    double feedback = -2.0 * predicted / (d * d);
    return atan(p->wheelbase * (curvature + feedback)) +
           p->understeer_gradient * p->speed * p->speed * curvature;
}
