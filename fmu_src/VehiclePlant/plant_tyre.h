/*
 * plant_tyre.h -- magic-formula tyre with combined slip, for VehiclePlant.
 *
 * Pure slip (Pacejka): F = D sin(C atan(B s - E (B s - atan(B s)))), with
 *   D = mu(Fz) Fz * road friction,  B = (cornering or slip stiffness) / (C D),
 * so the stiffness at zero slip is exactly the given one.
 * Load dependence:  mu(Fz) = mu0 (1 - k_mu (f - 1)),  f = Fz / Fz0;
 *   cornering stiffness C_alpha(Fz) = C_alpha0 f (1 + k_c (1 - f)) (degressive,
 *   held at its maximum for f beyond the peak), slip stiffness C_kappa0 f.
 * Combined slip: each slip is normalised by the slip at which its linear
 * force would reach the peak,  sx = kappa C_kappa / Dx,  sy = tan(alpha) C_alpha / Dy,
 * and with s = |(sx, sy)| each direction takes its pure-slip curve at the
 * common magnitude s, in the direction of (sx, sy):
 *   Fx = Dx MFx(s) sx / s,   Fy = Dy MFy(s) sy / s.
 * Pure slip is reproduced exactly, (Fx/Dx)^2 + (Fy/Dy)^2 <= 1 (a friction
 * ellipse), and the cost is one sqrt and two magic-formula evaluations.
 */
#ifndef PLANT_TYRE_H
#define PLANT_TYRE_H

#if defined(__GNUC__)
#pragma GCC visibility push(hidden)
#endif

typedef struct {
    double fz0;        /* N, nominal load */
    double mu_y;       /* lateral peak friction at fz0 */
    double mu_x;       /* longitudinal peak friction at fz0 */
    double k_mu;       /* friction load sensitivity */
    double c_alpha;    /* N/rad, cornering stiffness at fz0 */
    double k_c;        /* cornering-stiffness load sensitivity */
    double f_peak;     /* normalised load of the cornering-stiffness maximum */
    double c_kappa;    /* N, slip stiffness at fz0 */
    double cy, ey;     /* lateral shape and curvature */
    double cx, ex;     /* longitudinal shape and curvature */
    double sx_peak, sy_peak;   /* normalised slip of each pure-slip curve's peak (tyre_setup) */
} TyreParams;

/* Derive f_peak from k_c, and the normalised slips of the force peaks (call once after
 * filling the fields). */
void tyre_setup(TyreParams *t);

/* A contact patch come to rest: a combined slip (kappa, tan alpha, normalised and combined as in
 * tyre_forces) beyond its force peak at normal load fz (N) and road friction road_mu is scaled back,
 * its direction kept, to the slip of the rising branch with the same force (exact in pure slip; in
 * combined slip each direction's curve weighted by the direction): the deflection the patch carries
 * at rest.  Returns 1 when it changed the slips, 0 when they were within the peak. */
int tyre_rest_slips(const TyreParams *t, double fz, double road_mu, double *kappa, double *tan_alpha);

/* Cornering stiffness (N/rad) at normal load fz (N). */
double tyre_cornering_stiffness(const TyreParams *t, double fz);

/* Wheel-frame forces from the normal load fz (N), the road friction factor,
 * the longitudinal slip kappa (positive driving) and tan of the slip angle
 * (positive for a positive, leftward force). */
void tyre_forces(const TyreParams *t, double fz, double road_mu, double kappa, double tan_alpha,
                 double *fx, double *fy);

#if defined(__GNUC__)
#pragma GCC visibility pop
#endif

#endif /* PLANT_TYRE_H */
