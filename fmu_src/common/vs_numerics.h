/*
 * vs_numerics.h -- numerics shared by the model code of every FMU:
 * the internal fixed-step integrator, a seeded random generator whose state
 * lives in the FMU state, table interpolation and a sensor model.
 */
#ifndef VS_NUMERICS_H
#define VS_NUMERICS_H

#include <stdint.h>

#if defined(__GNUC__)
#pragma GCC visibility push(hidden)
#endif

/* ---- fixed-step integration ------------------------------------------- */

/* dx = f(t, x); ctx is the model's own data. */
typedef void (*vs_deriv_fn)(void *ctx, double t, const double *x, double *dx);

#define VS_MAX_STATES 64
/* The most internal steps one communication step may take (vs_substeps
 * never returns more; models refuse longer communication steps). */
#define VS_MAX_SUBSTEPS 10000000

/* Number of internal steps used to cover a communication step H with an
 * internal step no larger than h_int: ceil(H / h_int), with H an exact
 * multiple of h_int (to 1e-9 relative) giving exactly H / h_int steps;
 * at most VS_MAX_SUBSTEPS. */
int vs_substeps(double H, double h_int);

/* One classical Runge-Kutta 4 step of size h on x[0..n-1] (n <= VS_MAX_STATES). */
void vs_rk4_step(vs_deriv_fn f, void *ctx, double t, double h, double *x, int n);


/* ---- seeded random numbers (state is plain data: store it in ModelState) */

typedef struct {
    uint64_t s[2];
    double spare;          /* cached second normal deviate */
    int has_spare;
} VsRng;

void vs_rng_seed(VsRng *rng, uint64_t seed);
double vs_rng_uniform(VsRng *rng);   /* [0, 1) */
double vs_rng_normal(VsRng *rng);    /* N(0, 1) */

/* ---- tables ------------------------------------------------------------ */

/* Piecewise-linear interpolation in a table x[0..n-1] (strictly increasing),
 * held constant outside the range.  *hint caches the last interval (may be
 * NULL) so that monotone sweeps cost O(1). */
double vs_interp1(const double *x, const double *y, int n, double xq, int *hint);

/* ---- sensors ----------------------------------------------------------- */

/* A measured value: truth + bias + noise_std * N(0,1), then quantised to a
 * multiple of quantum (quantum <= 0: no quantisation), then clipped to
 * +-range (range <= 0: no clipping). */
double vs_sensor(double truth, double bias, double noise_std, double quantum, double range, VsRng *rng);

/* First-order lag y' = (u - y) / tau, exact for u held over h; tau <= 0
 * returns u. */
double vs_lag(double y, double u, double tau, double h);

/* Clamp v to [lo, hi]. */
double vs_clamp(double v, double lo, double hi);

#if defined(__GNUC__)
#pragma GCC visibility pop
#endif

#endif /* VS_NUMERICS_H */
