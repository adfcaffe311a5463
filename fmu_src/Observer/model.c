/* Observer: runs the engine (obs_engine.c) at the spec's sample time.
 *
 * Variables (generated from the spec, vsensor.cosim.observer_fmu): the Real
 * inputs first (value references 0..n_in-1, in the spec's order), then the
 * estimates, then their bounds; the Boolean output valid.
 *
 * Sampling: sample k is taken at t0 + k * sample_time from the inputs set
 * before the step that reaches it (in a Gauss-Seidel master, the upstream
 * outputs at that time).  A step that is a whole multiple of the sample time
 * runs that many samples (the inputs held over the step); a step that divides
 * it holds the outputs until a step ends on the next sample; any other step
 * gets fmi2Error with the reason. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "vs_fmu.h"

#define TOL 1e-6   /* of a sample time: how close a time must be to a sample */

static fmi2Status read_resource(VsInstance *c, const char *path, unsigned char **buf, size_t *n)
{
    FILE *f = fopen(path, "rb");
    long size;
    if (!f) return vs_error(c, "observer resource %s: cannot open it (missing?)", path);
    if (fseek(f, 0, SEEK_END) != 0 || (size = ftell(f)) < 0 || fseek(f, 0, SEEK_SET) != 0) {
        fclose(f);
        return vs_error(c, "observer resource %s: cannot determine its size", path);
    }
    if ((unsigned long)size > OBS_MAX_FILE) {
        fclose(f);
        return vs_error(c, "observer resource %s: %ld bytes, larger than the %u allowed (oversized)", path,
                        size, (unsigned)OBS_MAX_FILE);
    }
    *buf = (unsigned char *)malloc((size_t)size + 1);
    if (!*buf) {
        fclose(f);
        return vs_error(c, "observer resource %s: out of memory for %ld bytes", path, size);
    }
    *n = fread(*buf, 1, (size_t)size, f);
    fclose(f);
    if (*n != (size_t)size) {
        free(*buf);
        return vs_error(c, "observer resource %s: read %u of %ld bytes", path, (unsigned)*n, size);
    }
    return fmi2OK;
}

fmi2Status model_instantiate(VsInstance *c)
{
    char path[VS_STRLEN], err[OBS_ERRLEN];
    unsigned char *buf = NULL;
    size_t n = 0;
    int rc;
    ObsProgram *p = &c->res.prog;
    if (!c->resource_dir) return vs_error(c, "fmi2Instantiate: no fmuResourceLocation (file: URI) to load %s from", OBS_RESOURCE);
    if (vs_resolve_path(c, OBS_RESOURCE, path) != 0) return vs_error(c, "fmi2Instantiate: resource path too long");
    if (read_resource(c, path, &buf, &n) != fmi2OK) return fmi2Error;
    rc = obs_load(p, buf, n, err, sizeof err);
    free(buf);
    if (rc != 0) return vs_error(c, "fmi2Instantiate: observer resource %s: %s", path, err);
    if (p->n_in + 2 * p->n_out != VS_NR || VS_NB != 1) {
        obs_free(p);
        return vs_error(c, "fmi2Instantiate: observer resource %s has %u inputs and %u outputs, the model "
                        "description %d Real variables (inconsistent)", path, (unsigned)p->n_in,
                        (unsigned)p->n_out, VS_NR);
    }
    return fmi2OK;
}

void model_free_instance(VsInstance *c)
{
    obs_free(&c->res.prog);
}

static void publish(VsInstance *c)
{
    const ObsProgram *p = &c->res.prog;
    uint32_t k;
    for (k = 0; k < p->n_out; k++) {
        c->st.r[p->n_in + k] = M.obs.z[k];
        c->st.r[p->n_in + p->n_out + k] = M.obs.bound[k];
    }
    c->st.b[0] = M.obs.valid ? fmi2True : fmi2False;
}

fmi2Status model_initialize(VsInstance *c)
{
    const ObsProgram *p = &c->res.prog;
    if (!p->loaded) return vs_error(c, "observer: no program loaded");
    obs_reset(p, &M.obs);
    M.t0 = c->st.time;
    M.samples = 0;
    obs_sample(p, &M.obs, c->st.r);
    publish(c);
    return fmi2OK;
}

fmi2Status model_do_step(VsInstance *c, fmi2Real h)
{
    const ObsProgram *p = &c->res.prog;
    double Ts = p->sample_time, end = (c->st.time + h - M.t0) / Ts, ratio = h / Ts;
    double kend = floor(end + 0.5);
    if (M.samples < 0) M.samples = 0;   /* a restored state is data from outside */
    if (fabs(end - kend) < TOL) {
        long long target = (long long)kend;
        if (target < M.samples)
            return vs_error(c, "fmi2DoStep: step to t = %.17g ends before the last sample", c->st.time + h);
        if (fabs(ratio - floor(ratio + 0.5)) >= TOL && fabs(Ts / h - floor(Ts / h + 0.5)) >= TOL * Ts / h)
            return vs_error(c, "fmi2DoStep: communication step %g s is neither a multiple nor a divisor of the "
                            "observer's sample time %g s", h, Ts);
        if (target - M.samples > 1000000)
            return vs_error(c, "fmi2DoStep: step of %g s would run %lld samples", h, target - M.samples);
        while (M.samples < target) {
            obs_sample(p, &M.obs, c->st.r);
            M.samples++;
        }
        publish(c);
        return fmi2OK;
    }
    if (fabs(Ts / h - floor(Ts / h + 0.5)) < TOL * Ts / h) {
        if (floor(end) > (double)M.samples)
            return vs_error(c, "fmi2DoStep: step from t = %.17g by %g s passes the sample at %.17g without "
                            "ending on it", c->st.time, h, M.t0 + (M.samples + 1) * Ts);
        return fmi2OK;   /* hold the outputs between samples */
    }
    return vs_error(c, "fmi2DoStep: communication step %g s is neither a multiple nor a divisor of the "
                    "observer's sample time %g s", h, Ts);
}

void model_release(VsInstance *c)
{
    (void)c;   /* the program lives from instantiation to fmi2FreeInstance */
}
