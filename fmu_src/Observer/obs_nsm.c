/* obs_nsm.c -- structure "nsm" (code 4): nonlinear set membership on the residual
 * of a prior (vsensor.identify.nsm).  Per output j, at the normalised regressor
 * wn = (w - mean) @ transform over the reduced data set (points P_k, values v_k):
 *   up_j = min_k (v_kj + gamma_j ||wn - P_k||) + eps_j,
 *   lo_j = max_k (v_kj - gamma_j ||wn - P_k||) - eps_j,
 *   zhat_j = prior_j + (up_j + lo_j) / 2, bound_j = (up_j - lo_j) / 2.
 * w (and the linear prior's regressor) are lagged corrected inputs: each entry
 * is an (input, lag) pair read from a delay line of the inputs kept in the state
 * (filled with the first sample at the start, as the Python regressor pads).
 *
 * Block: u32 n_out, u32 depth (lags 0..depth-1), u32 dim, u32 N points,
 * u32 prior (0 none, 1 linear, 2 structure), u32 pdim (the linear prior's
 * regressor size, else 0); dim x (u32 input, u32 lag); f64 mean[dim],
 * f64 transform[dim][dim]; f64 gamma[n_out], f64 epsilon[n_out] (>= 0);
 * f64 points[N][dim], f64 values[N][n_out]; then the prior: linear: pdim x
 * (u32 input, u32 lag), f64 coef[n_out][pdim], f64 intercept[n_out];
 * structure: a nested structure code and block (not nsm) on the program's
 * front end.
 * State: the nested structure's state, then the delay line [depth][n_in]. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "obs_engine.h"

#define NSM_CODE 4
#define MAX_DIM 512
#define MAX_POINTS 200000
#define MAX_DEPTH 4096
enum { PRIOR_NONE = 0, PRIOR_LINEAR, PRIOR_STRUCTURE };

/* dim: [0] dim, [1] N, [2] depth, [3] prior kind, [4] pdim, [5] state offset of the delay line.
 * data: idx (2 * dim), mean, transform, gamma, eps, points, values, pidx (2 * pdim), coef, intercept;
 * the offsets of each are recomputed by layout(). */
typedef struct {
    const double *idx, *mean, *transform, *gamma, *eps, *points, *values, *pidx, *coef, *icpt;
} Layout;

static size_t data_size(const ObsStructure *s, const ObsProgram *p)
{
    size_t dim = s->dim[0], N = s->dim[1], pdim = s->dim[4], nz = p->n_out;
    return 2 * dim + dim + dim * dim + 2 * nz + N * (dim + nz) + 2 * pdim + nz * pdim + nz;
}

static void layout(const ObsStructure *s, const ObsProgram *p, Layout *L)
{
    size_t dim = s->dim[0], N = s->dim[1], pdim = s->dim[4], nz = p->n_out;
    const double *d = s->data;
    L->idx = d;
    L->mean = L->idx + 2 * dim;
    L->transform = L->mean + dim;
    L->gamma = L->transform + dim * dim;
    L->eps = L->gamma + nz;
    L->points = L->eps + nz;
    L->values = L->points + N * dim;
    L->pidx = L->values + N * nz;
    L->coef = L->pidx + 2 * pdim;
    L->icpt = L->coef + nz * pdim;
}

/* n (input, lag) pairs into dst as doubles, each checked against the inputs and the depth */
static int read_taps(ObsReader *r, double *dst, uint32_t n, uint32_t n_in, uint32_t depth, const char *what)
{
    uint32_t k, v[2];
    for (k = 0; k < n; k++) {
        if (obs_u32(r, &v[0], what) || obs_u32(r, &v[1], what)) return -1;
        if (v[0] >= n_in || v[1] >= depth)
            return obs_fail(r, "nsm %s %u: input %u lag %u outside %u inputs, %u lags", what, (unsigned)k,
                            (unsigned)v[0], (unsigned)v[1], (unsigned)n_in, (unsigned)depth);
        dst[2 * k] = v[0];
        dst[2 * k + 1] = v[1];
    }
    return 0;
}

static int load(ObsReader *r, ObsStructure *s, const ObsProgram *p)
{
    uint32_t nz, depth, dim, N, prior, pdim, k;
    size_t total;
    Layout L;
    if (obs_u32_max(r, &nz, p->n_out, p->n_out, "nsm outputs")) return -1;
    if (obs_u32_max(r, &depth, 1, MAX_DEPTH, "nsm delay-line depth")) return -1;
    if ((size_t)depth * p->n_in > OBS_MAX_SSTATE)
        return obs_fail(r, "nsm: a delay line of %u lags x %u inputs exceeds %d doubles", (unsigned)depth,
                        (unsigned)p->n_in, OBS_MAX_SSTATE);
    if (obs_u32_max(r, &dim, 1, MAX_DIM, "nsm regressor dimension")) return -1;
    if (obs_u32_max(r, &N, 1, MAX_POINTS, "nsm points")) return -1;
    if (obs_u32_max(r, &prior, PRIOR_NONE, PRIOR_STRUCTURE, "nsm prior kind")) return -1;
    if (obs_u32_max(r, &pdim, prior == PRIOR_LINEAR ? 1 : 0, prior == PRIOR_LINEAR ? OBS_MAX_WIDTH : 0,
                    "nsm prior dimension"))
        return -1;
    if ((size_t)N * (dim + nz) > OBS_MAX_DATA)
        return obs_fail(r, "nsm: %u points of %u numbers, at most %u numbers", (unsigned)N, (unsigned)(dim + nz),
                        OBS_MAX_DATA);
    s->dim[0] = dim;
    s->dim[1] = N;
    s->dim[2] = depth;
    s->dim[3] = prior;
    s->dim[4] = pdim;
    s->dim[5] = 0;
    total = data_size(s, p);
    s->data = (double *)calloc(total + 1, sizeof(double));
    if (!s->data) return obs_fail(r, "out of memory for %lu numbers", (unsigned long)total);
    s->ndata = total;
    layout(s, p, &L);
    if (read_taps(r, (double *)L.idx, dim, p->n_in, depth, "regressor entry")) return -1;
    if (obs_f64s(r, (double *)L.mean, dim, "nsm mean") ||
        obs_f64s(r, (double *)L.transform, (size_t)dim * dim, "nsm transform") ||
        obs_f64s(r, (double *)L.gamma, nz, "nsm gamma") || obs_f64s(r, (double *)L.eps, nz, "nsm epsilon"))
        return -1;
    for (k = 0; k < nz; k++)
        if (L.gamma[k] < 0 || L.eps[k] < 0)
            return obs_fail(r, "nsm output %u: gamma %g and epsilon %g must be >= 0", (unsigned)k, L.gamma[k], L.eps[k]);
    if (obs_f64s(r, (double *)L.points, (size_t)N * dim, "nsm points") ||
        obs_f64s(r, (double *)L.values, (size_t)N * nz, "nsm values"))
        return -1;
    s->nstate = (size_t)depth * p->n_in;
    if (prior == PRIOR_LINEAR) {
        if (read_taps(r, (double *)L.pidx, pdim, p->n_in, depth, "prior entry")) return -1;
        if (obs_f64s(r, (double *)L.coef, (size_t)nz * pdim, "nsm prior coefficients") ||
            obs_f64s(r, (double *)L.icpt, nz, "nsm prior intercept"))
            return -1;
    } else if (prior == PRIOR_STRUCTURE) {
        s->sub = (ObsStructure *)calloc(1, sizeof *s->sub);
        if (!s->sub) return obs_fail(r, "out of memory");
        if (obs_load_structure(r, s->sub, p, "nsm prior structure type")) return -1;
        if (s->sub->ops->code == NSM_CODE) return obs_fail(r, "nsm: the prior may not be an nsm structure");
        if (s->sub->nstate + s->nstate > OBS_MAX_SSTATE)
            return obs_fail(r, "nsm: the prior's state and the delay line exceed %d doubles", OBS_MAX_SSTATE);
        s->dim[5] = (uint32_t)s->sub->nstate;
        s->nstate += s->sub->nstate;
    }
    return 0;
}

static void step(const ObsStructure *s, const ObsProgram *p, double *state, int first, const double *x,
                 const double *ws, const double *f, double *z, double *bound)
{
    uint32_t dim = s->dim[0], N = s->dim[1], depth = s->dim[2], n_in = p->n_in, nz = p->n_out, i, j, k;
    double *line = state + s->dim[5];
    double w[MAX_DIM], wn[MAX_DIM], up[OBS_MAX_OUT], lo[OBS_MAX_OUT], pz[OBS_MAX_OUT];
    Layout L;
    layout(s, p, &L);
    /* the delay line, newest first: line[lag * n_in + input] */
    if (first)
        for (k = 0; k < depth; k++) memcpy(line + (size_t)k * n_in, x, n_in * sizeof(double));
    else {
        memmove(line + n_in, line, (size_t)(depth - 1) * n_in * sizeof(double));
        memcpy(line, x, n_in * sizeof(double));
    }
    for (i = 0; i < dim; i++) w[i] = line[(size_t)L.idx[2 * i + 1] * n_in + (size_t)L.idx[2 * i]] - L.mean[i];
    for (j = 0; j < dim; j++) wn[j] = 0.0;
    for (i = 0; i < dim; i++) {
        const double *row = L.transform + (size_t)i * dim;
        double wi = w[i];
        if (wi == 0.0) continue;
        for (j = 0; j < dim; j++) wn[j] += wi * row[j];
    }
    for (j = 0; j < nz; j++) {
        up[j] = INFINITY;
        lo[j] = -INFINITY;
    }
    for (k = 0; k < N; k++) {
        const double *pk = L.points + (size_t)k * dim, *vk = L.values + (size_t)k * nz;
        double acc = 0.0, d;
        for (i = 0; i < dim; i++) {
            double e = wn[i] - pk[i];
            acc += e * e;
        }
        d = sqrt(acc);
        for (j = 0; j < nz; j++) {
            double g = d * L.gamma[j], u = g + vk[j], l = vk[j] - g;
            if (u < up[j]) up[j] = u;
            if (l > lo[j]) lo[j] = l;
        }
    }
    if (s->dim[3] == PRIOR_LINEAR) {
        uint32_t pdim = s->dim[4];
        for (j = 0; j < nz; j++) {
            double acc = 0.0;
            for (i = 0; i < pdim; i++)
                acc += L.coef[(size_t)j * pdim + i] * line[(size_t)L.pidx[2 * i + 1] * n_in + (size_t)L.pidx[2 * i]];
            pz[j] = acc + L.icpt[j];
        }
    } else if (s->dim[3] == PRIOR_STRUCTURE) {
        s->sub->ops->step(s->sub, p, state, first, x, ws, f, pz, bound);
    } else
        for (j = 0; j < nz; j++) pz[j] = 0.0;
    for (j = 0; j < nz; j++) {
        double u = up[j] + L.eps[j], l = lo[j] - L.eps[j];
        z[j] = pz[j] + 0.5 * (u + l);
        bound[j] = 0.5 * (u - l);
    }
}

const ObsStructureOps obs_nsm_ops = {NSM_CODE, "nsm", 1, load, step};
