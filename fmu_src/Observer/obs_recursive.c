/* obs_recursive.c -- structure "recursive" (code 2), the output-error form:
 * x[k] = coefficients[k] . ws + intercept[k], zhat[k] = x[k] + sum_j ar[k][j-1] zhat_{t-j}[k],
 * at rest before the first sample: zhat_{-j}[k] = x_0[k] / (1 - sum_j ar[k][j-1]).
 * Block: the linear block, u32 nar (1..64), f64 ar[n_out][nar].  State: the last nar zhat per output. */
#include <math.h>

#include "obs_engine.h"

#define MAX_AR 64

int obs_load_linear_block(ObsReader *r, ObsStructure *s, const ObsProgram *p, size_t extra);

static int load(ObsReader *r, ObsStructure *s, const ObsProgram *p)
{
    uint32_t nar, k, j;
    size_t off;
    if (obs_load_linear_block(r, s, p, (size_t)p->n_out * MAX_AR)) return -1;
    if (obs_u32_max(r, &nar, 1, MAX_AR, "ar order")) return -1;
    off = (size_t)p->n_out * (p->width + 1);
    if (obs_f64s(r, s->data + off, (size_t)p->n_out * nar, "ar")) return -1;
    for (k = 0; k < p->n_out; k++) {
        double sum = 0.0;
        for (j = 0; j < nar; j++) sum += s->data[off + (size_t)k * nar + j];
        if (!(fabs(1.0 - sum) > 1e-12)) return obs_fail(r, "ar of output %u: 1 - sum(ar) = 0 (not at rest)", (unsigned)k);
    }
    s->dim[0] = nar;
    s->nstate = (size_t)p->n_out * nar;
    return 0;
}

static void step(const ObsStructure *s, const ObsProgram *p, double *state, int first, const double *xc,
                 const double *ws, const double *f, double *z, double *bound)
{
    uint32_t k, j, nar = s->dim[0];
    size_t off = (size_t)p->n_out * (p->width + 1);
    (void)xc; (void)f; (void)bound;
    for (k = 0; k < p->n_out; k++) {
        const double *ar = s->data + off + (size_t)k * nar;
        double *h = state + (size_t)k * nar;   /* h[j-1] = zhat_{t-j} */
        double x = obs_dot(s->data + (size_t)k * p->width, ws, p->width) + s->data[(size_t)p->n_out * p->width + k];
        double acc = x;
        if (first) {
            double sum = 0.0;
            for (j = 0; j < nar; j++) sum += ar[j];
            for (j = 0; j < nar; j++) h[j] = x / (1.0 - sum);
        }
        for (j = 0; j < nar; j++) acc += ar[j] * h[j];
        for (j = nar - 1; j > 0; j--) h[j] = h[j - 1];
        h[0] = acc;
        z[k] = acc;
    }
}

const ObsStructureOps obs_recursive_ops = {2, "recursive", 0, load, step};
