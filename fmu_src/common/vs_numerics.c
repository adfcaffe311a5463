/* vs_numerics.c -- see vs_numerics.h */
#include <math.h>
#include <string.h>
#include "vs_numerics.h"

int vs_substeps(double H, double h_int)
{
    double q;
    int n;
    if (!(h_int > 0.0) || !(H > 0.0)) return 1;
    q = H / h_int;
    if (!(q < (double)VS_MAX_SUBSTEPS)) return VS_MAX_SUBSTEPS;
    n = (int)floor(q + 0.5);
    if (n >= 1 && fabs(q - (double)n) <= 1e-9 * q) return n;
    n = (int)ceil(q);
    return n < 1 ? 1 : n;
}

void vs_rk4_step(vs_deriv_fn f, void *ctx, double t, double h, double *x, int n)
{
    double k1[VS_MAX_STATES], k2[VS_MAX_STATES], k3[VS_MAX_STATES], k4[VS_MAX_STATES];
    double xt[VS_MAX_STATES];
    int j;
    f(ctx, t, x, k1);
    for (j = 0; j < n; j++) xt[j] = x[j] + 0.5 * h * k1[j];
    f(ctx, t + 0.5 * h, xt, k2);
    for (j = 0; j < n; j++) xt[j] = x[j] + 0.5 * h * k2[j];
    f(ctx, t + 0.5 * h, xt, k3);
    for (j = 0; j < n; j++) xt[j] = x[j] + h * k3[j];
    f(ctx, t + h, xt, k4);
    for (j = 0; j < n; j++) x[j] += h / 6.0 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j]);
}

/* xorshift128+ seeded through splitmix64 */
static uint64_t splitmix64(uint64_t *x)
{
    uint64_t z = (*x += 0x9E3779B97F4A7C15ULL);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
    return z ^ (z >> 31);
}

void vs_rng_seed(VsRng *rng, uint64_t seed)
{
    uint64_t x = seed;
    rng->s[0] = splitmix64(&x);
    rng->s[1] = splitmix64(&x);
    if (rng->s[0] == 0 && rng->s[1] == 0) rng->s[1] = 1;
    rng->spare = 0.0;
    rng->has_spare = 0;
}

static uint64_t next_u64(VsRng *rng)
{
    uint64_t s1 = rng->s[0];
    const uint64_t s0 = rng->s[1];
    rng->s[0] = s0;
    s1 ^= s1 << 23;
    rng->s[1] = s1 ^ s0 ^ (s1 >> 17) ^ (s0 >> 26);
    return rng->s[1] + s0;
}

double vs_rng_uniform(VsRng *rng)
{
    return (double)(next_u64(rng) >> 11) * (1.0 / 9007199254740992.0);
}

double vs_rng_normal(VsRng *rng)
{
    double u, v, s, f;
    if (rng->has_spare) {
        rng->has_spare = 0;
        return rng->spare;
    }
    do {
        u = 2.0 * vs_rng_uniform(rng) - 1.0;
        v = 2.0 * vs_rng_uniform(rng) - 1.0;
        s = u * u + v * v;
    } while (s >= 1.0 || s == 0.0);
    f = sqrt(-2.0 * log(s) / s);
    rng->spare = v * f;
    rng->has_spare = 1;
    return u * f;
}

double vs_interp1(const double *x, const double *y, int n, double xq, int *hint)
{
    int i = hint ? *hint : 0;
    double w;
    if (n <= 0) return 0.0;
    if (n == 1 || xq <= x[0]) return y[0];
    if (xq >= x[n - 1]) return y[n - 1];
    if (i < 0 || i > n - 2) i = 0;
    if (x[i] > xq) {            /* search backwards from the hint */
        while (i > 0 && x[i] > xq) i--;
    } else {
        while (i < n - 2 && x[i + 1] <= xq) i++;
    }
    if (hint) *hint = i;
    w = (xq - x[i]) / (x[i + 1] - x[i]);
    return y[i] + w * (y[i + 1] - y[i]);
}

double vs_sensor(double truth, double bias, double noise_std, double quantum, double range, VsRng *rng)
{
    double v = truth + bias;
    if (noise_std > 0.0) v += noise_std * vs_rng_normal(rng);
    if (quantum > 0.0) v = quantum * floor(v / quantum + 0.5);
    if (range > 0.0) v = vs_clamp(v, -range, range);
    return v;
}

double vs_lag(double y, double u, double tau, double h)
{
    if (!(tau > 0.0)) return u;
    return u + (y - u) * exp(-h / tau);
}

double vs_clamp(double v, double lo, double hi)
{
    return v < lo ? lo : (v > hi ? hi : v);
}
