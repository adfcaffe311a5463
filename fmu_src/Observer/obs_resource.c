/* obs_resource.c -- the strict loader of the observer's binary resource.
 *
 * Layout (little-endian; written by vsensor.identify.observer_resource):
 *   "VSOBSERV" magic (8 bytes), u32 version (1), u32 flags (0),
 *   u64 total file size, the body, u32 CRC-32 (zlib) of every byte before it.
 * Body: u32 n_in, u32 n_out, f64 sample_time; per input f64 min, max;
 *   u32 n_corr, per correction u32 type + its block; u32 n_feat, per feature
 *   u32 op, u32 nargs, u32 args[], u32 nweights, f64 weights[], i32 lag;
 *   u32 width, f64 mean[width], f64 scale[width]; u32 domain_of, u32 n,
 *   u32 idx[n], f64 min[n], f64 max[n]; u32 bound_type [, f64 value[n_out]];
 *   u32 n_sections, f64 sections[n][6] (b0 b1 b2 1 a1 a2), f64 initial[n][2]
 *   (the output filter, identify/output_filter.py; 0 sections: none);
 *   u32 structure code + the structure's block (its C file).
 * Every read is bounds checked, every count against a limit, every index
 * against what it indexes, every float must be finite; the body must be
 * consumed exactly. */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "obs_engine.h"

#define OBS_MAGIC "VSOBSERV"
#define OBS_VERSION 2u
#define OBS_HEADER 24u

uint32_t obs_crc32(const unsigned char *buf, size_t n)
{
    uint32_t crc = 0xFFFFFFFFu;
    size_t i;
    int k;
    for (i = 0; i < n; i++) {
        crc ^= buf[i];
        for (k = 0; k < 8; k++) crc = (crc >> 1) ^ (0xEDB88320u & (0u - (crc & 1u)));
    }
    return crc ^ 0xFFFFFFFFu;
}

int obs_fail(ObsReader *r, const char *fmt, ...)
{
    va_list ap;
    if (r->failed) return -1;
    r->failed = 1;
    va_start(ap, fmt);
    vsnprintf(r->err, sizeof r->err, fmt, ap);
    va_end(ap);
    return -1;
}

static uint32_t le32(const unsigned char *q)
{
    return (uint32_t)q[0] | (uint32_t)q[1] << 8 | (uint32_t)q[2] << 16 | (uint32_t)q[3] << 24;
}

static uint64_t le64(const unsigned char *q)
{
    return (uint64_t)le32(q) | (uint64_t)le32(q + 4) << 32;
}

int obs_u32(ObsReader *r, uint32_t *v, const char *what)
{
    if (r->failed) return -1;
    if (r->n - r->pos < 4) return obs_fail(r, "truncated: %s at byte %u", what, (unsigned)r->pos);
    *v = le32(r->p + r->pos);
    r->pos += 4;
    return 0;
}

int obs_u32_max(ObsReader *r, uint32_t *v, uint32_t lo, uint32_t hi, const char *what)
{
    if (obs_u32(r, v, what)) return -1;
    if (*v < lo || *v > hi)
        return obs_fail(r, "%s = %u at byte %u is outside %u..%u", what, (unsigned)*v,
                        (unsigned)(r->pos - 4), (unsigned)lo, (unsigned)hi);
    return 0;
}

int obs_f64s(ObsReader *r, double *dst, size_t n, const char *what)
{
    size_t i;
    if (r->failed) return -1;
    if ((r->n - r->pos) / 8 < n)
        return obs_fail(r, "truncated: %u values of %s at byte %u", (unsigned)n, what, (unsigned)r->pos);
    for (i = 0; i < n; i++) {
        uint64_t u = le64(r->p + r->pos + 8 * i);
        double d;
        memcpy(&d, &u, sizeof d);
        if (!isfinite(d))
            return obs_fail(r, "%s[%u] at byte %u is not finite", what, (unsigned)i,
                            (unsigned)(r->pos + 8 * i));
        dst[i] = d;
    }
    r->pos += 8 * n;
    return 0;
}

static int load_correction(ObsReader *r, ObsProgram *p, ObsCorrection *c)
{
    ObsWheelRadius *w = &c->wr;
    uint32_t idx[6];
    double par[7];
    int k;
    if (obs_u32(r, &c->type, "correction type")) return -1;
    if (c->type != OBS_CORR_WHEEL_RADIUS)
        return obs_fail(r, "unknown correction type %u", (unsigned)c->type);
    for (k = 0; k < 6; k++) {
        if (obs_u32(r, &idx[k], "wheel_radius input index")) return -1;
        if (idx[k] >= p->n_in && !(k == 5 && idx[k] == UINT32_MAX))
            return obs_fail(r, "wheel_radius: input index %u of %u inputs", (unsigned)idx[k],
                            (unsigned)p->n_in);
    }
    memcpy(w->wheel, idx, sizeof w->wheel);
    w->steer = idx[4];
    w->ay = idx[5];
    if (obs_u32_max(r, &w->hold_samples, 0, 1000000, "wheel_radius hold samples")) return -1;
    if (obs_f64s(r, par, 7, "wheel_radius parameters") || obs_f64s(r, w->initial, 4, "wheel_radius initial"))
        return -1;
    w->steer_max = par[0];
    w->speed_min = par[1];
    w->ay_max = par[2];
    w->slip_max = par[3];
    w->rate = par[4];
    w->max_correction = par[5];
    w->radius = par[6];
    for (k = 0; k < 7; k++)
        if (par[k] < 0) return obs_fail(r, "wheel_radius parameter %d = %g is negative", k, par[k]);
    if (!(w->rate > 0 && w->rate <= 1) || !(w->radius > 0))
        return obs_fail(r, "wheel_radius: rate %g must be in (0, 1], radius %g > 0", w->rate, w->radius);
    for (k = 0; k < 4; k++)
        if (!(w->initial[k] > 0)) return obs_fail(r, "wheel_radius initial[%d] = %g must be > 0", k, w->initial[k]);
    return 0;
}

static int load_feature(ObsReader *r, ObsProgram *p, uint32_t j)
{
    ObsFeature *f = &p->feat[j];
    static const uint32_t need[OBS_N_OPS] = {1, 0, 2, 1, 2, 1, 1};
    uint32_t k, lag;
    if (obs_u32_max(r, &f->op, 0, OBS_N_OPS - 1, "feature op")) return -1;
    if (obs_u32_max(r, &f->nargs, 1, OBS_MAX_ARGS, "feature argument count")) return -1;
    if (need[f->op] && f->nargs != need[f->op])
        return obs_fail(r, "feature %u: op %u takes %u arguments, not %u", (unsigned)j, (unsigned)f->op,
                        (unsigned)need[f->op], (unsigned)f->nargs);
    for (k = 0; k < f->nargs; k++) {
        uint32_t limit = (f->op == OBS_OP_INPUT || f->op == OBS_OP_LINEAR) ? p->n_in : j;
        if (obs_u32(r, &f->args[k], "feature argument")) return -1;
        if (f->args[k] >= limit)
            return obs_fail(r, "feature %u: argument %u = %u is not %s (%u)", (unsigned)j, (unsigned)k,
                            (unsigned)f->args[k], limit == p->n_in ? "an input" : "an earlier feature",
                            (unsigned)limit);
    }
    if (obs_u32_max(r, &f->nweights, 0, OBS_MAX_ARGS, "feature weight count")) return -1;
    if ((f->op == OBS_OP_LINEAR && f->nweights != f->nargs) || (f->op == OBS_OP_RATIO && f->nweights != 1) ||
        (f->op == OBS_OP_FILTER && f->nweights != 3 && f->nweights != 4) || (f->op == OBS_OP_DIGRESSIVE && f->nweights != 2) ||
        ((f->op == OBS_OP_INPUT || f->op == OBS_OP_PRODUCT || f->op == OBS_OP_ABS) && f->nweights != 0))
        return obs_fail(r, "feature %u: %u weights do not fit op %u", (unsigned)j, (unsigned)f->nweights,
                        (unsigned)f->op);
    if (obs_f64s(r, f->weights, f->nweights, "feature weights")) return -1;
    if (f->op == OBS_OP_RATIO && !(f->weights[0] > 0))
        return obs_fail(r, "feature %u: ratio floor %g must be > 0", (unsigned)j, f->weights[0]);
    if (f->op == OBS_OP_FILTER && !(fabs(f->weights[0]) < 1))
        return obs_fail(r, "feature %u: filter pole %g must lie inside (-1, 1)", (unsigned)j, f->weights[0]);
    if (f->op == OBS_OP_FILTER && f->nweights == 4 && f->weights[3] != 0.0 && f->weights[3] != 1.0)
        return obs_fail(r, "feature %u: filter start %g must be 0 (at rest) or 1 (steady state)", (unsigned)j,
                        f->weights[3]);
    if (f->op == OBS_OP_DIGRESSIVE && !(f->weights[0] > 0 && f->weights[0] <= 1 && f->weights[1] > 0))
        return obs_fail(r, "feature %u: digressive needs digressivity in (0, 1] and knee > 0", (unsigned)j);
    if (obs_u32(r, &lag, "feature lag")) return -1;
    f->lag = (int32_t)lag;
    if (f->lag < -1 || f->lag >= OBS_MAX_RING)
        return obs_fail(r, "feature %u: lag %d outside -1..%d", (unsigned)j, (int)f->lag, OBS_MAX_RING - 1);
    if ((uint32_t)(f->lag + 1) > p->ring) p->ring = (uint32_t)(f->lag + 1);
    return 0;
}

int obs_load_structure(ObsReader *r, ObsStructure *s, const ObsProgram *p, const char *what)
{
    uint32_t code;
    if (obs_u32(r, &code, what)) return -1;
    s->ops = obs_structure_ops(code);
    if (!s->ops) return obs_fail(r, "unknown structure type %u", (unsigned)code);
    if (s->ops->load(r, s, p)) return obs_fail(r, "structure %s: invalid", s->ops->name);
    if (s->nstate > OBS_MAX_SSTATE)
        return obs_fail(r, "structure %s needs %u doubles of state, at most %d", s->ops->name,
                        (unsigned)s->nstate, OBS_MAX_SSTATE);
    return 0;
}

void obs_structure_free(ObsStructure *s)
{
    if (s->sub) {
        obs_structure_free(s->sub);
        free(s->sub);
        s->sub = NULL;
    }
    free(s->data);
    s->data = NULL;
    s->ndata = 0;
}

/* The output filter: stable second-order sections (a0 = 1, poles inside the unit circle). */
static int load_output_filter(ObsReader *r, ObsProgram *p)
{
    uint32_t k;
    if (obs_u32_max(r, &p->n_sos, 0, OBS_MAX_SOS, "output filter sections")) return -1;
    for (k = 0; k < p->n_sos; k++)
        if (obs_f64s(r, p->sos[k], 6, "output filter section")) return -1;
    for (k = 0; k < p->n_sos; k++)
        if (obs_f64s(r, p->sos_zi[k], 2, "output filter initial state")) return -1;
    for (k = 0; k < p->n_sos; k++) {
        const double *q = p->sos[k];
        if (q[3] != 1.0) return obs_fail(r, "output filter section %u: a0 = %g, must be 1", (unsigned)k, q[3]);
        if (!(fabs(q[5]) < 1.0 && fabs(q[4]) < 1.0 + q[5]))
            return obs_fail(r, "output filter section %u: a1 = %g, a2 = %g is not stable", (unsigned)k, q[4], q[5]);
    }
    return 0;
}

static int load_body(ObsReader *r, ObsProgram *p)
{
    uint32_t k, width = 0;
    if (obs_u32_max(r, &p->n_in, 1, OBS_MAX_IN, "number of inputs")) return -1;
    if (obs_u32_max(r, &p->n_out, 1, OBS_MAX_OUT, "number of outputs")) return -1;
    if (obs_f64s(r, &p->sample_time, 1, "sample_time")) return -1;
    if (!(p->sample_time >= 1e-6 && p->sample_time <= 10.0))
        return obs_fail(r, "sample_time = %g s is outside 1e-6..10 s", p->sample_time);
    for (k = 0; k < p->n_in; k++) {
        double mm[2];
        if (obs_f64s(r, mm, 2, "input range")) return -1;
        if (mm[0] > mm[1]) return obs_fail(r, "input %u: min %g > max %g", (unsigned)k, mm[0], mm[1]);
        p->in_min[k] = mm[0];
        p->in_max[k] = mm[1];
    }
    if (obs_u32_max(r, &p->n_corr, 0, OBS_MAX_CORR, "number of corrections")) return -1;
    for (k = 0; k < p->n_corr; k++)
        if (load_correction(r, p, &p->corr[k])) return -1;
    if (obs_u32_max(r, &p->n_feat, 0, OBS_MAX_FEAT, "number of features")) return -1;
    p->ring = 1;
    for (k = 0; k < p->n_feat; k++) {
        if (load_feature(r, p, k)) return -1;
        width += (uint32_t)(p->feat[k].lag + 1);
    }
    if (obs_u32_max(r, &p->width, 0, OBS_MAX_WIDTH, "regressor width")) return -1;
    if (p->width != width)
        return obs_fail(r, "regressor width %u differs from the features' lags (%u)", (unsigned)p->width,
                        (unsigned)width);
    if (obs_f64s(r, p->mean, p->width, "normalisation mean") ||
        obs_f64s(r, p->scale, p->width, "normalisation scale"))
        return -1;
    for (k = 0; k < p->width; k++)
        if (!(p->scale[k] > 0)) return obs_fail(r, "normalisation scale[%u] = %g must be > 0", (unsigned)k, p->scale[k]);
    if (obs_u32_max(r, &p->domain_of, OBS_DOMAIN_NONE, OBS_DOMAIN_INPUTS, "domain kind")) return -1;
    if (obs_u32_max(r, &p->n_domain, 0, OBS_MAX_DOMAIN, "domain size")) return -1;
    for (k = 0; k < p->n_domain; k++) {
        uint32_t limit = p->domain_of == OBS_DOMAIN_FEATURES ? p->n_feat : p->domain_of == OBS_DOMAIN_INPUTS ? p->n_in : 0;
        if (obs_u32(r, &p->domain_idx[k], "domain index")) return -1;
        if (p->domain_idx[k] >= limit)
            return obs_fail(r, "domain index %u = %u outside 0..%d", (unsigned)k, (unsigned)p->domain_idx[k],
                            (int)limit - 1);
    }
    if (obs_f64s(r, p->domain_min, p->n_domain, "domain min") || obs_f64s(r, p->domain_max, p->n_domain, "domain max"))
        return -1;
    for (k = 0; k < p->n_domain; k++)
        if (p->domain_min[k] > p->domain_max[k]) return obs_fail(r, "domain %u: min > max", (unsigned)k);
    if (obs_u32_max(r, &p->bound_type, OBS_BOUND_NONE, OBS_BOUND_STRUCTURE, "bound type")) return -1;
    if (p->bound_type == OBS_BOUND_CONSTANT) {
        if (obs_f64s(r, p->bound, p->n_out, "bound value")) return -1;
        for (k = 0; k < p->n_out; k++)
            if (p->bound[k] < 0) return obs_fail(r, "bound value[%u] = %g is negative", (unsigned)k, p->bound[k]);
    }
    if (load_output_filter(r, p)) return -1;
    if (obs_load_structure(r, &p->st, p, "structure type")) return -1;
    if (p->bound_type == OBS_BOUND_STRUCTURE && !p->st.ops->has_bound)
        return obs_fail(r, "bound type 'structure' but structure %s computes no bound", p->st.ops->name);
    if (r->pos != r->n) return obs_fail(r, "%u trailing bytes after the structure", (unsigned)(r->n - r->pos));
    return 0;
}

int obs_load(ObsProgram *p, const unsigned char *buf, size_t n, char *err, size_t errlen)
{
    ObsReader r;
    uint32_t version, flags, crc;
    uint64_t total;
    memset(p, 0, sizeof *p);
    memset(&r, 0, sizeof r);
    if (!buf || n < OBS_HEADER + 4) {
        snprintf(err, errlen, "%u bytes: too short for an observer resource", (unsigned)n);
        return -1;
    }
    if (n > OBS_MAX_FILE) {
        snprintf(err, errlen, "%lu bytes: larger than the %u bytes an observer resource may have",
                 (unsigned long)n, (unsigned)OBS_MAX_FILE);
        return -1;
    }
    if (memcmp(buf, OBS_MAGIC, 8) != 0) {
        snprintf(err, errlen, "not an observer resource (magic differs)");
        return -1;
    }
    version = le32(buf + 8);
    flags = le32(buf + 12);
    total = le64(buf + 16);
    if (version != OBS_VERSION) {
        snprintf(err, errlen, "resource version %u: this FMU reads version %u", (unsigned)version, OBS_VERSION);
        return -1;
    }
    if (flags != 0) {
        snprintf(err, errlen, "resource flags 0x%x: unknown", (unsigned)flags);
        return -1;
    }
    if (total != (uint64_t)n) {
        snprintf(err, errlen, "resource is %lu bytes, its header says %lu (truncated or padded)",
                 (unsigned long)n, (unsigned long)total);
        return -1;
    }
    crc = le32(buf + n - 4);
    if (obs_crc32(buf, n - 4) != crc) {
        snprintf(err, errlen, "checksum mismatch: CRC-32 0x%08x, recorded 0x%08x (corrupted)",
                 (unsigned)obs_crc32(buf, n - 4), (unsigned)crc);
        return -1;
    }
    r.p = buf;
    r.n = n - 4;
    r.pos = OBS_HEADER;
    if (load_body(&r, p)) {
        snprintf(err, errlen, "%s", r.err[0] ? r.err : "invalid");
        obs_free(p);
        return -1;
    }
    p->loaded = 1;
    return 0;
}

void obs_free(ObsProgram *p)
{
    obs_structure_free(&p->st);
    p->loaded = 0;
}
