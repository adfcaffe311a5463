/* plant_tyre.c -- see plant_tyre.h */
#include <math.h>
#include "plant_tyre.h"

#if defined(__GNUC__)
#pragma GCC visibility push(hidden)
#endif

void tyre_setup(TyreParams *t)
{
    /* d/df [f (1 + k (1 - f))] = 1 + k - 2 k f = 0 */
    t->f_peak = t->k_c > 0.0 ? (1.0 + t->k_c) / (2.0 * t->k_c) : 1e30;
}

double tyre_cornering_stiffness(const TyreParams *t, double fz)
{
    double f = fz / t->fz0;
    if (f > t->f_peak) f = t->f_peak;
    return t->c_alpha * f * (1.0 + t->k_c * (1.0 - f));
}

/* sin(C atan(X - E (X - atan X))) with X = B s already formed: the pure-slip
 * magic formula normalised to D = 1. */
static double magic(double x, double c, double e)
{
    return sin(c * atan(x - e * (x - atan(x))));
}

void tyre_forces(const TyreParams *t, double fz, double road_mu, double kappa, double tan_alpha,
                 double *fx, double *fy)
{
    double f, mu, dx, dy, ca, ck, sx, sy, s;
    if (!(fz > 0.0)) {              /* wheel off the ground */
        *fx = 0.0;
        *fy = 0.0;
        return;
    }
    f = fz / t->fz0;
    mu = 1.0 - t->k_mu * (f - 1.0);
    if (mu < 0.2) mu = 0.2;         /* keep the peak positive at extreme loads */
    mu *= road_mu * fz;
    dy = t->mu_y * mu;
    dx = t->mu_x * mu;
    ca = tyre_cornering_stiffness(t, fz);
    ck = t->c_kappa * f;
    sx = kappa * ck / dx;
    sy = tan_alpha * ca / dy;
    s = sqrt(sx * sx + sy * sy);
    if (s < 1e-9) {                 /* linear limit, avoids 0/0 */
        *fx = ck * kappa;
        *fy = ca * tan_alpha;
        return;
    }
    /* B s = (stiffness / (C D)) * slip = s / C for the normalised slip s */
    *fx = dx * magic(s / t->cx, t->cx, t->ex) * (sx / s);
    *fy = dy * magic(s / t->cy, t->cy, t->ey) * (sy / s);
}

#if defined(__GNUC__)
#pragma GCC visibility pop
#endif
