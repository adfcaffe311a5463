/* obs_statespace.c -- structure "statespace" (code 5): the seed's state-space
 * virtual sensor, speed-scheduled (vsensor.identify.statespace).  With v = [ws; 1]
 * (the front end's regressor: the model inputs u then the measured y, then 1)
 * and lam the hat weights of the schedule feature s between the points
 * (clipped at the ends),
 *   zhat = C_T(s) x + D_T(s) v,   x <- A_T(s) x + B_T(s) v,
 * each matrix sum_p lam_p M_p; x starts at the model's equilibrium for the
 * first sample: (I - A(s)) x = B(s) u + c(s).
 *
 * Block: u32 n_out, u32 nx (1..32), u32 m (model inputs, <= width), u32 schedule
 * feature, u32 P (1..64); f64 points[P] (increasing); f64 A[P][nx][nx],
 * B[P][nx][m], c[P][nx] (the model); f64 AT[P][nx][nx], BT[P][nx][nv],
 * CT[P][n_out][nx], DT[P][n_out][nv] (the observer), nv = width + 1.
 * State: x[nx]. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "obs_engine.h"

#define MAX_NX 32
#define MAX_P 64
#define MAX_NV (OBS_MAX_WIDTH + 1)

typedef struct {
    const double *points, *A, *B, *c, *AT, *BT, *CT, *DT;
} Layout;

/* dim: [0] nx, [1] m, [2] schedule feature, [3] P, [4] nv */
static void layout(const ObsStructure *s, const ObsProgram *p, Layout *L)
{
    size_t nx = s->dim[0], m = s->dim[1], P = s->dim[3], nv = s->dim[4], nz = p->n_out;
    L->points = s->data;
    L->A = L->points + P;
    L->B = L->A + P * nx * nx;
    L->c = L->B + P * nx * m;
    L->AT = L->c + P * nx;
    L->BT = L->AT + P * nx * nx;
    L->CT = L->BT + P * nx * nv;
    L->DT = L->CT + P * nz * nx;
}

static int load(ObsReader *r, ObsStructure *s, const ObsProgram *p)
{
    uint32_t nz, nx, m, feat, P, k;
    size_t nv, total;
    Layout L;
    if (obs_u32_max(r, &nz, p->n_out, p->n_out, "statespace outputs")) return -1;
    if (obs_u32_max(r, &nx, 1, MAX_NX, "statespace states")) return -1;
    if (obs_u32_max(r, &m, 1, p->width, "statespace model inputs")) return -1;
    if (obs_u32(r, &feat, "statespace schedule feature")) return -1;
    if (feat >= p->n_feat)
        return obs_fail(r, "statespace schedule: feature %u of %u", (unsigned)feat, (unsigned)p->n_feat);
    if (obs_u32_max(r, &P, 1, MAX_P, "statespace scheduling points")) return -1;
    nv = (size_t)p->width + 1;
    total = P * (1 + 2 * (size_t)nx * nx + (size_t)nx * m + nx + (size_t)nx * nv + (size_t)nz * nx + (size_t)nz * nv);
    if (total > OBS_MAX_DATA) return obs_fail(r, "statespace: %lu numbers, at most %u", (unsigned long)total, OBS_MAX_DATA);
    s->dim[0] = nx;
    s->dim[1] = m;
    s->dim[2] = feat;
    s->dim[3] = P;
    s->dim[4] = (uint32_t)nv;
    s->data = (double *)calloc(total + 1, sizeof(double));
    if (!s->data) return obs_fail(r, "out of memory for %lu numbers", (unsigned long)total);
    s->ndata = total;
    layout(s, p, &L);
    if (obs_f64s(r, s->data, total, "statespace points and matrices")) return -1;
    for (k = 1; k < P; k++)
        if (!(L.points[k] > L.points[k - 1])) return obs_fail(r, "statespace schedule: points not increasing");
    s->nstate = nx;
    return 0;
}

/* lam[P]: numpy's clip + searchsorted(side="right") + linear interpolation (identify.statespace.hat_weights) */
static void weights(double v, const double *pts, uint32_t P, double *lam)
{
    uint32_t i, k = 0;
    double frac;
    for (i = 0; i < P; i++) lam[i] = 0.0;
    if (P == 1) { lam[0] = 1.0; return; }
    v = v < pts[0] ? pts[0] : (v > pts[P - 1] ? pts[P - 1] : v);
    while (k + 1 < P && pts[k + 1] <= v) k++;
    if (k > P - 2) k = P - 2;
    frac = (v - pts[k]) / (pts[k + 1] - pts[k]);
    lam[k] = 1.0 - frac;
    lam[k + 1] = frac;
}

/* M(s) = sum_p lam_p M_p for an (r x c) matrix */
static void blend(const double *M, const double *lam, uint32_t P, size_t n, double *out)
{
    size_t i;
    uint32_t q;
    for (i = 0; i < n; i++) out[i] = 0.0;
    for (q = 0; q < P; q++) {
        if (lam[q] == 0.0) continue;
        for (i = 0; i < n; i++) out[i] += lam[q] * M[q * n + i];
    }
}

/* solve a x = b (n x n, a and b overwritten) by Gaussian elimination with partial pivoting, as LAPACK's
 * dgesv; a singular matrix leaves x = 0 */
static void solve(double *a, double *b, uint32_t n, double *x)
{
    uint32_t i, j, k, piv;
    for (k = 0; k < n; k++) {
        double best = fabs(a[k * n + k]);
        piv = k;
        for (i = k + 1; i < n; i++)
            if (fabs(a[i * n + k]) > best) { best = fabs(a[i * n + k]); piv = i; }
        if (!(best > 0)) { for (i = 0; i < n; i++) x[i] = 0.0; return; }
        if (piv != k) {
            double t;
            for (j = 0; j < n; j++) { t = a[k * n + j]; a[k * n + j] = a[piv * n + j]; a[piv * n + j] = t; }
            t = b[k]; b[k] = b[piv]; b[piv] = t;
        }
        for (i = k + 1; i < n; i++) {
            double l = a[i * n + k] / a[k * n + k];
            for (j = k + 1; j < n; j++) a[i * n + j] -= l * a[k * n + j];
            b[i] -= l * b[k];
        }
    }
    for (i = n; i-- > 0;) {
        double acc = b[i];
        for (j = i + 1; j < n; j++) acc -= a[i * n + j] * x[j];
        x[i] = acc / a[i * n + i];
    }
}

static void step(const ObsStructure *s, const ObsProgram *p, double *state, int first, const double *x,
                 const double *ws, const double *f, double *z, double *bound)
{
    uint32_t nx = s->dim[0], m = s->dim[1], P = s->dim[3], nv = s->dim[4], nz = p->n_out, i, j;
    double lam[MAX_P], v[MAX_NV], M[MAX_NX * MAX_NX], bv[MAX_NX], xn[MAX_NX];
    Layout L;
    (void)x; (void)bound;
    layout(s, p, &L);
    weights(f[s->dim[2]], L.points, P, lam);
    memcpy(v, ws, (size_t)(nv - 1) * sizeof(double));
    v[nv - 1] = 1.0;
    if (first) {   /* the model's equilibrium for the first input */
        double rhs[MAX_NX];
        blend(L.A, lam, P, (size_t)nx * nx, M);
        for (i = 0; i < nx * nx; i++) M[i] = (i % (nx + 1) == 0 ? 1.0 : 0.0) - M[i];
        blend(L.c, lam, P, nx, rhs);
        for (i = 0; i < nx; i++) {
            double acc = 0.0;
            uint32_t q, jj;
            for (jj = 0; jj < m; jj++) {
                double b = 0.0;
                for (q = 0; q < P; q++) b += lam[q] * L.B[((size_t)q * nx + i) * m + jj];
                acc += b * v[jj];
            }
            rhs[i] += acc;
        }
        solve(M, rhs, nx, state);
    }
    /* zhat = C_T x + D_T v */
    for (i = 0; i < nz; i++) {
        double acc = 0.0, dv = 0.0;
        uint32_t q;
        for (j = 0; j < nx; j++) {
            double c = 0.0;
            for (q = 0; q < P; q++) c += lam[q] * L.CT[((size_t)q * nz + i) * nx + j];
            acc += c * state[j];
        }
        for (j = 0; j < nv; j++) {
            double d = 0.0;
            for (q = 0; q < P; q++) d += lam[q] * L.DT[((size_t)q * nz + i) * nv + j];
            dv += d * v[j];
        }
        z[i] = acc + dv;
    }
    /* x <- A_T x + B_T v */
    blend(L.AT, lam, P, (size_t)nx * nx, M);
    for (i = 0; i < nx; i++) {
        double acc = 0.0;
        uint32_t q;
        for (j = 0; j < nv; j++) {
            double b = 0.0;
            for (q = 0; q < P; q++) b += lam[q] * L.BT[((size_t)q * nx + i) * nv + j];
            acc += b * v[j];
        }
        bv[i] = acc;
    }
    for (i = 0; i < nx; i++) xn[i] = obs_dot(M + (size_t)i * nx, state, nx) + bv[i];
    memcpy(state, xn, nx * sizeof(double));
}

const ObsStructureOps obs_statespace_ops = {5, "statespace", 0, load, step};
