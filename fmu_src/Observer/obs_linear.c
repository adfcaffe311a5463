/* obs_linear.c -- structure "linear" (code 1): zhat[k] = coefficients[k] . ws + intercept[k].
 * Block: u32 n_out, f64 coefficients[n_out][width], f64 intercept[n_out]. */
#include <stdlib.h>

#include "obs_engine.h"

/* Shared with obs_recursive.c: the block of a linear form into s->data. */
int obs_load_linear_block(ObsReader *r, ObsStructure *s, const ObsProgram *p, size_t extra);
int obs_load_linear_block(ObsReader *r, ObsStructure *s, const ObsProgram *p, size_t extra)
{
    uint32_t nz;
    size_t n;
    if (obs_u32_max(r, &nz, p->n_out, p->n_out, "linear outputs")) return -1;
    n = (size_t)nz * (p->width + 1);
    s->data = (double *)calloc(n + extra + 1, sizeof(double));
    if (!s->data) return obs_fail(r, "out of memory for %u coefficients", (unsigned)n);
    s->ndata = n + extra;
    if (obs_f64s(r, s->data, (size_t)nz * p->width, "coefficients")) return -1;
    return obs_f64s(r, s->data + (size_t)nz * p->width, nz, "intercept");
}

static int load(ObsReader *r, ObsStructure *s, const ObsProgram *p)
{
    s->nstate = 0;
    return obs_load_linear_block(r, s, p, 0);
}

static void step(const ObsStructure *s, const ObsProgram *p, double *state, int first, const double *x,
                 const double *ws, const double *f, double *z, double *bound)
{
    uint32_t k;
    (void)state; (void)first; (void)x; (void)f; (void)bound;
    for (k = 0; k < p->n_out; k++)
        z[k] = obs_dot(s->data + (size_t)k * p->width, ws, p->width) + s->data[(size_t)p->n_out * p->width + k];
}

const ObsStructureOps obs_linear_ops = {1, "linear", 0, load, step};
