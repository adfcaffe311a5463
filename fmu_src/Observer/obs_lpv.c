/* obs_lpv.c -- structure "lpv" (code 3): coefficients piecewise linear in schedules.
 * phi_j = prod_s hat_s,j_s(f[feature_s]) over the tensor grid of the knots (first
 * schedule slowest); zhat[k] = sum_j phi_j (coefficients[k][j] . ws + intercept[k][j]).
 * Block: u32 n_sched (1..4), per schedule u32 feature, u32 n_knots (1..64),
 * f64 knots[] (increasing); f64 coefficients[n_out][K][width], f64 intercept[n_out][K]. */
#include <stdlib.h>

#include "obs_engine.h"

#define MAX_SCHED 4
#define MAX_KNOTS 64
#define MAX_VERTICES 4096

/* dim: [0] n_sched, [1..4] feature index, [5] K; data: knots (MAX_SCHED * MAX_KNOTS),
 * then coefficients, then intercepts.  Knot counts are kept in the knots block header. */
static int load(ObsReader *r, ObsStructure *s, const ObsProgram *p)
{
    uint32_t ns, k, i, K = 1, nk[MAX_SCHED], feat[MAX_SCHED];
    double knots[MAX_SCHED][MAX_KNOTS];
    size_t ncoef, base = MAX_SCHED * (MAX_KNOTS + 1);
    if (obs_u32_max(r, &ns, 1, MAX_SCHED, "lpv schedules")) return -1;
    for (k = 0; k < ns; k++) {
        if (obs_u32(r, &feat[k], "lpv schedule feature")) return -1;
        if (feat[k] >= p->n_feat) return obs_fail(r, "lpv schedule %u: feature %u of %u", (unsigned)k,
                                                   (unsigned)feat[k], (unsigned)p->n_feat);
        if (obs_u32_max(r, &nk[k], 1, MAX_KNOTS, "lpv knots")) return -1;
        if (obs_f64s(r, knots[k], nk[k], "lpv knots")) return -1;
        for (i = 1; i < nk[k]; i++)
            if (!(knots[k][i] > knots[k][i - 1])) return obs_fail(r, "lpv schedule %u: knots not increasing", (unsigned)k);
        K *= nk[k];
        if (K > MAX_VERTICES) return obs_fail(r, "lpv: more than %d vertices", MAX_VERTICES);
    }
    ncoef = (size_t)p->n_out * K * (p->width + 1);
    if (ncoef > OBS_MAX_DATA) return obs_fail(r, "lpv: %lu coefficients, at most %u", (unsigned long)ncoef, OBS_MAX_DATA);
    s->data = (double *)calloc(base + ncoef + 1, sizeof(double));
    if (!s->data) return obs_fail(r, "out of memory for %lu coefficients", (unsigned long)ncoef);
    s->ndata = base + ncoef;
    for (k = 0; k < ns; k++) {
        s->data[k * (MAX_KNOTS + 1)] = nk[k];
        for (i = 0; i < nk[k]; i++) s->data[k * (MAX_KNOTS + 1) + 1 + i] = knots[k][i];
        s->dim[1 + k] = feat[k];
    }
    s->dim[0] = ns;
    s->dim[5] = K;
    s->nstate = 0;
    if (obs_f64s(r, s->data + base, (size_t)p->n_out * K * p->width, "lpv coefficients")) return -1;
    return obs_f64s(r, s->data + base + (size_t)p->n_out * K * p->width, (size_t)p->n_out * K, "lpv intercept");
}

/* hat weights of rho between knots, as numpy.interp of the unit vectors computes them */
static void hat(double rho, const double *kn, uint32_t n, double *phi)
{
    uint32_t i;
    for (i = 0; i < n; i++) phi[i] = 0.0;
    if (n == 1 || rho <= kn[0]) { phi[0] = 1.0; return; }
    if (rho >= kn[n - 1]) { phi[n - 1] = 1.0; return; }
    if (rho != rho) { for (i = 0; i < n; i++) phi[i] = rho; return; }
    for (i = 0; i + 1 < n && !(rho < kn[i + 1]); i++) {}
    {
        double d = kn[i + 1] - kn[i];
        phi[i] = (-1.0 / d) * (rho - kn[i]) + 1.0;
        phi[i + 1] = (1.0 / d) * (rho - kn[i]);
    }
}

static void step(const ObsStructure *s, const ObsProgram *p, double *state, int first, const double *x,
                 const double *ws, const double *f, double *z, double *bound)
{
    uint32_t ns = s->dim[0], K = s->dim[5], sc, j, k;
    double phi[MAX_SCHED][MAX_KNOTS];
    size_t base = MAX_SCHED * (MAX_KNOTS + 1);
    const double *coef = s->data + base, *icpt = coef + (size_t)p->n_out * K * p->width;
    (void)state; (void)first; (void)x; (void)bound;
    for (sc = 0; sc < ns; sc++) {
        const double *kb = s->data + sc * (MAX_KNOTS + 1);
        hat(f[s->dim[1 + sc]], kb + 1, (uint32_t)kb[0], phi[sc]);
    }
    for (k = 0; k < p->n_out; k++) z[k] = 0.0;
    for (j = 0; j < K; j++) {
        /* vertex j: index per schedule, first schedule slowest */
        double w = 1.0;
        uint32_t rest = j;
        for (sc = ns; sc-- > 0;) {
            uint32_t nk = (uint32_t)s->data[sc * (MAX_KNOTS + 1)];
            w *= phi[sc][rest % nk];
            rest /= nk;
        }
        for (k = 0; k < p->n_out; k++)
            z[k] += w * (obs_dot(coef + ((size_t)k * K + j) * p->width, ws, p->width) + icpt[(size_t)k * K + j]);
    }
}

const ObsStructureOps obs_lpv_ops = {3, "lpv", 0, load, step};
