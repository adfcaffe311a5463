/* plant_tyre.c -- see plant_tyre.h */
#include <math.h>
#include "plant_tyre.h"

#if defined(__GNUC__)
#pragma GCC visibility push(hidden)
#endif

/* Normalised slip s of the peak of sin(C atan(X - E (X - atan X))), X = s / C: where
 * C atan(X - E (X - atan X)) = pi / 2 (X - E (X - atan X) grows with X for E <= 1); none
 * (1e30) when C <= 1, a curve that never falls. */
static double peak_slip(double c, double e)
{
    double target, lo = 0.0, hi = 1.0;
    int k;
    if (!(c > 1.0)) return 1e30;
    target = tan(1.5707963267948966 / c);
    while (hi - e * (hi - atan(hi)) < target && hi < 1e6) hi *= 2.0;
    for (k = 0; k < 60; k++) {
        double mid = 0.5 * (lo + hi);
        if (mid - e * (mid - atan(mid)) < target) lo = mid; else hi = mid;
    }
    return c * 0.5 * (lo + hi);
}

void tyre_setup(TyreParams *t)
{
    /* d/df [f (1 + k (1 - f))] = 1 + k - 2 k f = 0 */
    t->f_peak = t->k_c > 0.0 ? (1.0 + t->k_c) / (2.0 * t->k_c) : 1e30;
    t->sx_peak = peak_slip(t->cx, t->ex);
    t->sy_peak = peak_slip(t->cy, t->ey);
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

/* Friction peak mu(Fz) Fz * road friction, before the direction's own mu. */
static double peak_force(const TyreParams *t, double fz, double road_mu)
{
    double mu = 1.0 - t->k_mu * (fz / t->fz0 - 1.0);
    if (mu < 0.2) mu = 0.2;         /* keep the peak positive at extreme loads */
    return mu * (road_mu * fz);
}

/* The slip of the rising branch [0, peak] with the force of normalised slip s > peak beyond the
 * peak: magic(s1 / c) = magic(s / c), by bisection (the rising branch is monotone). */
static double rising_slip(double s, double c, double e, double peak)
{
    const double f = magic(s / c, c, e);
    double lo = 0.0, hi = peak;
    int k;
    if (!(f > 0.0)) return 0.0;
    for (k = 0; k < 50; k++) {
        const double mid = 0.5 * (lo + hi);
        if (magic(mid / c, c, e) < f) lo = mid; else hi = mid;
    }
    return 0.5 * (lo + hi);
}

int tyre_rest_slips(const TyreParams *t, double fz, double road_mu, double *kappa, double *tan_alpha)
{
    const double d = peak_force(t, fz, road_mu), ck = t->c_kappa * fz / t->fz0;
    const double ca = tyre_cornering_stiffness(t, fz), dx = t->mu_x * d, dy = t->mu_y * d;
    double sx, sy, s, wx, s_rest;
    if (!(fz > 0.0) || !(dx > 0.0) || !(dy > 0.0) || !(ck > 0.0) || !(ca > 0.0)) return 0;
    sx = *kappa * ck / dx;                /* the normalised slips, combined as in tyre_forces */
    sy = *tan_alpha * ca / dy;
    s = sqrt(sx * sx + sy * sy);
    if (!(s > t->sx_peak) && !(s > t->sy_peak)) return 0;
    /* each direction's curve gives its rising-branch slip (s itself up to its own peak); the combined
     * slip takes them weighted by the direction (exact in pure slip), the direction kept */
    wx = sx * sx / (s * s);
    s_rest = wx * (s > t->sx_peak ? rising_slip(s, t->cx, t->ex, t->sx_peak) : s)
             + (1.0 - wx) * (s > t->sy_peak ? rising_slip(s, t->cy, t->ey, t->sy_peak) : s);
    if (!(s_rest < s)) return 0;
    *kappa *= s_rest / s;
    *tan_alpha *= s_rest / s;
    return 1;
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
    mu = peak_force(t, fz, road_mu);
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
