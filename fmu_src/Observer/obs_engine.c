/* obs_engine.c -- one sample of an observer (identify/SPEC.md): raw inputs ->
 * plausibility -> corrections -> features -> lagged, standardised regressor
 * -> structure -> output filter -> bound and validity.  Mirrors vsensor.identify.spec.predict
 * operation for operation. */
#include <math.h>
#include <string.h>

#include "obs_engine.h"

double obs_dot(const double *a, const double *b, size_t n)
{
    double acc = 0.0;
    size_t i;
    for (i = 0; i < n; i++) acc += a[i] * b[i];
    return acc;
}

void obs_reset(const ObsProgram *p, ObsState *s)
{
    uint32_t k;
    memset(s, 0, sizeof *s);
    for (k = 0; k < p->n_corr && k < OBS_MAX_CORR; k++)
        memcpy(s->corr_s[k], p->corr[k].wr.initial, sizeof s->corr_s[k]);
}

/* wheel_radius (vsensor.identify.corrections.step): learn one factor per wheel
 * while driving straight, multiply the wheel speeds by the clipped factors. */
static void wheel_radius(const ObsWheelRadius *c, long long *count, double *sf, double *x)
{
    double w[4], front, rear, axle[4];
    int k, g;
    for (k = 0; k < 4; k++) w[k] = x[c->wheel[k]];
    *count = fabs(x[c->steer]) < c->steer_max ? *count + 1 : 0;
    front = (w[0] + w[1]) / 2;
    rear = (w[2] + w[3]) / 2;
    axle[0] = axle[1] = front;
    axle[2] = axle[3] = rear;
    g = *count >= (long long)c->hold_samples && c->radius * ((w[0] + w[1] + w[2] + w[3]) / 4) > c->speed_min &&
        (c->ay == UINT32_MAX || fabs(x[c->ay]) < c->ay_max) && rear != 0 && front != 0;
    for (k = 0; g && k < 4; k++) g = w[k] != 0 && fabs(w[k] / axle[k] - 1.0) < c->slip_max;
    if (g) g = fabs(front / rear - 1.0) < c->slip_max;
    if (g)
        for (k = 0; k < 4; k++) sf[k] += c->rate * (axle[k] / w[k] - sf[k]);
    for (k = 0; k < 4; k++) {
        double f = sf[k], lo = 1.0 - c->max_correction, hi = 1.0 + c->max_correction;
        f = f < lo ? lo : (f > hi ? hi : f);
        x[c->wheel[k]] = w[k] * f;
    }
}

/* One feature at this sample; first: the first sample (a filter with start 1 begins in the steady
 * state of its first input). */
static double feature(const ObsFeature *f, const double *x, const double *fv, double *z, int first)
{
    double acc = 0.0, den, v, y;
    uint32_t i;
    switch (f->op) {
    case OBS_OP_FILTER:   /* f_t = a f_{t-1} + b0 g_t + b1 g_{t-1}, as scipy.signal.lfilter (from rest,
                           * or with start 1 from lfilter_zi times the first sample) */
        v = fv[f->args[0]];
        if (first && f->nweights == 4 && f->weights[3] == 1.0)   /* lfilter_zi: steady response to v */
            *z = (f->weights[2] + f->weights[0] * f->weights[1]) / (1.0 - f->weights[0]) * v;
        y = f->weights[1] * v + *z;
        *z = v * f->weights[2] - y * -f->weights[0];
        return y;
    case OBS_OP_DIGRESSIVE:
        v = fv[f->args[0]];
        return v * (f->weights[0] + (1.0 - f->weights[0]) / (1.0 + fabs(v) / f->weights[1]));
    case OBS_OP_INPUT: return x[f->args[0]];
    case OBS_OP_LINEAR:
        for (i = 0; i < f->nargs; i++) acc += f->weights[i] * x[f->args[i]];
        return acc;
    case OBS_OP_PRODUCT: return fv[f->args[0]] * fv[f->args[1]];
    case OBS_OP_ABS: return fabs(fv[f->args[0]]);
    default:
        den = fv[f->args[1]];
        return fv[f->args[0]] / (den > f->weights[0] ? den : f->weights[0]);
    }
}

/* The output filter on each estimate: second-order sections in transposed direct form II, as
 * scipy.signal.sosfilt, at rest on the first estimate (state = unit initial state x zhat_0). */
static void output_filter(const ObsProgram *p, ObsState *s, int first)
{
    uint32_t k, j;
    for (k = 0; k < p->n_out; k++) {
        double v = s->z[k], v0 = v;
        if (!isfinite(v)) continue;   /* never let NaN into the state */
        for (j = 0; j < p->n_sos; j++) {
            const double *q = p->sos[j];
            double *zs = s->sos_z[k][j], y;
            if (first) {   /* sosfilt_zi is per unit input of the whole cascade */
                zs[0] = p->sos_zi[j][0] * v0;
                zs[1] = p->sos_zi[j][1] * v0;
            }
            y = q[0] * v + zs[0];
            zs[0] = q[1] * v - q[4] * y + zs[1];
            zs[1] = q[2] * v - q[5] * y;
            v = y;
        }
        s->z[k] = v;
    }
}

void obs_sample(const ObsProgram *p, ObsState *s, const double *xin)
{
    double x[OBS_MAX_IN], fv[OBS_MAX_FEAT], ws[OBS_MAX_WIDTH];
    uint32_t i, j, k, R = p->ring, w = 0;
    int valid = 1, first = !s->started, pos;
    /* the state may come from outside (a restored FMU state): keep indices in range */
    if (s->ring_head < 0 || (uint32_t)s->ring_head >= R) s->ring_head = 0;
    for (i = 0; i < p->n_in; i++) {
        double v = xin[i];
        if (!(v >= p->in_min[i] && v <= p->in_max[i])) valid = 0;   /* also NaN */
        if (!isfinite(v)) v = first ? 0.0 : s->last_x[i];            /* never let NaN into the state */
        s->last_x[i] = x[i] = v;
    }
    for (k = 0; k < p->n_corr; k++)
        wheel_radius(&p->corr[k].wr, &s->corr_count[k], s->corr_s[k], x);
    for (j = 0; j < p->n_feat; j++) fv[j] = feature(&p->feat[j], x, fv, &s->filt_z[j], first);
    /* ring of each feature, newest at ring_head; the first sample fills it */
    s->ring_head = first ? 0 : (int)((s->ring_head + 1) % R);
    for (j = 0; j < p->n_feat; j++) {
        double *ring = s->ring + (size_t)j * R;
        if (first) for (i = 0; i < R; i++) ring[i] = fv[j];
        else ring[s->ring_head] = fv[j];
        for (i = 0, pos = s->ring_head; (int32_t)i <= p->feat[j].lag; i++, w++) {
            ws[w] = (ring[pos] - p->mean[w]) / p->scale[w];
            pos = pos == 0 ? (int)R - 1 : pos - 1;
        }
    }
    p->st.ops->step(&p->st, p, s->sstate, first, x, ws, fv, s->z, s->bound);
    if (p->n_sos) output_filter(p, s, first);
    if (p->bound_type == OBS_BOUND_CONSTANT) memcpy(s->bound, p->bound, p->n_out * sizeof(double));
    else if (p->bound_type == OBS_BOUND_NONE) for (k = 0; k < p->n_out; k++) s->bound[k] = NAN;
    for (k = 0; k < p->n_domain; k++) {
        double v = p->domain_of == OBS_DOMAIN_FEATURES ? fv[p->domain_idx[k]] : x[p->domain_idx[k]];
        if (!(v >= p->domain_min[k] && v <= p->domain_max[k])) valid = 0;
    }
    s->valid = valid;
    s->started = 1;
}
