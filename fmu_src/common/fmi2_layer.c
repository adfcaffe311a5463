/*
 * fmi2_layer.c -- the FMI 2.0 co-simulation layer common to every vsensor FMU.
 *
 * It owns the instance, enforces the FMI state machine (each function checks
 * the current state against a mask of the states it is allowed in), checks
 * value references, causality/variability and values and logs through the
 * importer's callback.  FMU state get/set/serialisation is in fmi2_state.c;
 * what the two share is in vs_layer.h.
 * The model code (model.c) only fills in the callbacks of vs_fmu.h.
 *
 * Errors: every error is logged and returns fmi2Error; the instance then is
 * in the error state, from which only get, reset, state handling and free
 * are allowed (FMI 2.0, section 2.1.3 / 4.2.4).
 */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "vs_layer.h"

/* Only the fmi2* functions are exported (declared with default visibility in
 * fmi2Functions.h); every other function here is static, and the helpers
 * declared in vs_fmu.h and vs_layer.h are hidden. */

static const char *state_name(int s)
{
    switch (s) {
    case VS_INSTANTIATED: return "instantiated";
    case VS_INIT_MODE: return "initializationMode";
    case VS_STEP_COMPLETE: return "stepComplete";
    case VS_STEP_IN_PROGRESS: return "stepInProgress";
    case VS_STEP_FAILED: return "stepFailed";
    case VS_STEP_CANCELED: return "stepCanceled";
    case VS_TERMINATED: return "terminated";
    case VS_ERROR: return "error";
    case VS_FATAL: return "fatal";
    default: return "unknown";
    }
}

/* ---- logging -------------------------------------------------------------- */

static const char *const log_categories[] = {
    VS_LOG_EVENTS, VS_LOG_WARNING, VS_LOG_DISCARD, VS_LOG_ERROR,
    VS_LOG_FATAL, VS_LOG_PENDING, VS_LOG_ALL
};
#define N_LOG_CATEGORIES ((int)(sizeof log_categories / sizeof log_categories[0]))

static int category_index(const char *category)
{
    int k;
    for (k = 0; k < N_LOG_CATEGORIES; k++)
        if (strcmp(category, log_categories[k]) == 0) return k;
    return -1;
}

static void vs_vlog(VsInstance *c, fmi2Status status, const char *category, const char *fmt, va_list ap)
{
    char raw[768], msg[1536];
    size_t i, j = 0;
    int k = category_index(category);
    int is_status = status == fmi2Warning || status == fmi2Discard || status == fmi2Error ||
                    status == fmi2Fatal;
    if (!c || !c->cb.logger) return;
    /* Problems are always reported; debug messages only when enabled. */
    if (!is_status && !(c->logging_on && k >= 0 && (c->log_mask & (1u << k)))) return;
    vsnprintf(raw, sizeof raw, fmt, ap);
    /* The logger treats the message as a format string: escape '%'. */
    for (i = 0; raw[i] && j + 2 < sizeof msg; i++) {
        if (raw[i] == '%') msg[j++] = '%';
        msg[j++] = raw[i];
    }
    msg[j] = '\0';
    c->cb.logger(c->cb.componentEnvironment, c->instance_name ? c->instance_name : "?", status,
                 category, msg);
}

void vs_log(VsInstance *c, fmi2Status status, const char *category, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    vs_vlog(c, status, category, fmt, ap);
    va_end(ap);
}

fmi2Status vs_error(VsInstance *c, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    vs_vlog(c, fmi2Error, VS_LOG_ERROR, fmt, ap);
    va_end(ap);
    return fmi2Error;
}

fmi2Status vs_fail(VsInstance *c, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    vs_vlog(c, fmi2Error, VS_LOG_ERROR, fmt, ap);
    va_end(ap);
    c->fmi_state = VS_ERROR;
    return fmi2Error;
}

int vs_allowed(VsInstance *c, const char *fn, int mask)
{
    if (!c) return 0;
    if (c->fmi_state & mask) return 1;
    vs_fail(c, "%s: not allowed in state %s", fn, state_name(c->fmi_state));
    return 0;
}

#define CHECK_ARRAY(fn, p, n)                                                   \
    if ((n) > 0 && !(p)) return vs_fail(c, "%s: %s is NULL for %u values", fn, #p, \
                                     (unsigned)(n));

/* ---- instance life cycle -------------------------------------------------- */

static void set_start_values(VsInstance *c)
{
    int k;
    memset(&c->st, 0, sizeof c->st);
    memcpy(c->st.r, vs_real_start, sizeof c->st.r);
    memcpy(c->st.i, vs_int_start, sizeof c->st.i);
    memcpy(c->st.b, vs_bool_start, sizeof c->st.b);
    for (k = 0; k < VS_NS; k++) {
        strncpy(c->st.s[k], vs_string_start[k] ? vs_string_start[k] : "", VS_STRLEN - 1);
        c->st.s[k][VS_STRLEN - 1] = '\0';
    }
    c->start_time = 0.0;
    c->stop_time = 0.0;
    c->stop_time_defined = 0;
    c->dirty = 1;
}

static int hexval(char ch)
{
    if (ch >= '0' && ch <= '9') return ch - '0';
    if (ch >= 'a' && ch <= 'f') return ch - 'a' + 10;
    if (ch >= 'A' && ch <= 'F') return ch - 'A' + 10;
    return -1;
}

/* fmuResourceLocation "file:///dir/" (or "file:/dir/") to a local path. */
static char *resource_path(const char *uri)
{
    const char *p;
    char *out;
    size_t n, j = 0;
    if (!uri) return NULL;
    if (strncmp(uri, "file:///", 8) == 0) p = uri + 7;
    else if (strncmp(uri, "file://localhost/", 17) == 0) p = uri + 16;
    else if (strncmp(uri, "file:/", 6) == 0) p = uri + 5;
    else return NULL;
    n = strlen(p);
    out = (char *)calloc(n + 2, 1);
    if (!out) return NULL;
    while (*p) {
        if (p[0] == '%' && hexval(p[1]) >= 0 && hexval(p[2]) >= 0) {
            out[j++] = (char)(hexval(p[1]) * 16 + hexval(p[2]));
            p += 3;
        } else {
            out[j++] = *p++;
        }
    }
    if (j > 0 && out[j - 1] != '/') out[j++] = '/';
    out[j] = '\0';
    return out;
}

int vs_resolve_path(const VsInstance *c, const char *name, char *out)
{
    int n;
    if (!name || !name[0]) return -1;
    if (name[0] == '/' || !c->resource_dir) n = snprintf(out, VS_STRLEN, "%s", name);
    else n = snprintf(out, VS_STRLEN, "%s%s", c->resource_dir, name);
    return (n < 0 || n >= VS_STRLEN) ? -1 : 0;
}

void vs_release_model(VsInstance *c)
{
    if (c->resources_ready) model_release(c);
    c->resources_ready = 0;
}

fmi2Status vs_initialize_model(VsInstance *c)
{
    fmi2Status s;
    vs_release_model(c);
    s = vs_check_parameters(c);
    if (s != fmi2OK) return s;
    s = model_initialize(c);
    if (s == fmi2OK || s == fmi2Warning) {
        c->resources_ready = 1;
        c->dirty = 0;
    } else {
        model_release(c);
    }
    return s;
}

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }

const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation,
                              const fmi2CallbackFunctions *functions, fmi2Boolean visible,
                              fmi2Boolean loggingOn)
{
    VsInstance tmp, *c;
    (void)visible;
    memset(&tmp, 0, sizeof tmp);
    if (functions) tmp.cb = *functions;
    tmp.instance_name = (char *)(instanceName ? instanceName : "?");
    if (!functions || !functions->logger) return NULL; /* nowhere to report anything */
    if (!instanceName || !instanceName[0]) {
        vs_error(&tmp, "fmi2Instantiate: instanceName is empty");
        return NULL;
    }
    if (fmuType != fmi2CoSimulation) {
        vs_error(&tmp, "fmi2Instantiate: %s supports co-simulation only (fmuType = %d)",
                 MODEL_IDENTIFIER, (int)fmuType);
        return NULL;
    }
    if (!fmuGUID || strcmp(fmuGUID, MODEL_GUID) != 0) {
        vs_error(&tmp, "fmi2Instantiate: guid %s does not match the binary's %s",
                 fmuGUID ? fmuGUID : "(null)", MODEL_GUID);
        return NULL;
    }
    c = (VsInstance *)calloc(1, sizeof *c);
    if (!c) {
        vs_error(&tmp, "fmi2Instantiate: out of memory (%u bytes)", (unsigned)sizeof *c);
        return NULL;
    }
    c->cb = *functions;
    c->instance_name = (char *)calloc(strlen(instanceName) + 1, 1);
    if (!c->instance_name) {
        free(c);
        vs_error(&tmp, "fmi2Instantiate: out of memory");
        return NULL;
    }
    strcpy(c->instance_name, instanceName);
    c->resource_dir = resource_path(fmuResourceLocation);
    c->logging_on = loggingOn;
    c->log_mask = loggingOn ? ~0u : 0u;
    set_start_values(c);
    c->fmi_state = VS_INSTANTIATED;
#ifdef VS_MODEL_INSTANTIATE
    if (model_instantiate(c) > fmi2Warning) {
        model_free_instance(c);
        free(c->resource_dir);
        free(c->instance_name);
        free(c);
        return NULL;
    }
#endif
    vs_log(c, fmi2OK, VS_LOG_EVENTS, "instantiated %s (%s)", MODEL_IDENTIFIER, MODEL_GUID);
    return c;
}

void fmi2FreeInstance(fmi2Component comp)
{
    VsInstance *c = (VsInstance *)comp;
    if (!c) return;
    vs_release_model(c);
#ifdef VS_MODEL_INSTANTIATE
    model_free_instance(c);
#endif
    free(c->resource_dir);
    free(c->instance_name);
    free(c);
}

fmi2Status fmi2SetDebugLogging(fmi2Component comp, fmi2Boolean loggingOn, size_t nCategories,
                               const fmi2String categories[])
{
    size_t k;
    CHECK_STATE("fmi2SetDebugLogging", MASK_ANY)
    CHECK_ARRAY("fmi2SetDebugLogging", categories, nCategories)
    c->logging_on = loggingOn;
    if (nCategories == 0) {
        c->log_mask = loggingOn ? ~0u : 0u;
        return fmi2OK;
    }
    c->log_mask = 0u;
    for (k = 0; k < nCategories; k++) {
        int i = categories[k] ? category_index(categories[k]) : -1;
        if (i < 0)
            return vs_fail(c, "fmi2SetDebugLogging: unknown log category \"%s\"",
                        categories[k] ? categories[k] : "(null)");
        if (i == N_LOG_CATEGORIES - 1) c->log_mask = ~0u; /* logAll */
        else c->log_mask |= 1u << i;
    }
    return fmi2OK;
}

fmi2Status fmi2SetupExperiment(fmi2Component comp, fmi2Boolean toleranceDefined,
                               fmi2Real tolerance, fmi2Real startTime,
                               fmi2Boolean stopTimeDefined, fmi2Real stopTime)
{
    CHECK_STATE("fmi2SetupExperiment", VS_INSTANTIATED)
    (void)toleranceDefined;
    (void)tolerance;
    if (!isfinite(startTime)) return vs_fail(c, "fmi2SetupExperiment: startTime is not finite");
    if (stopTimeDefined && (!isfinite(stopTime) || stopTime < startTime))
        return vs_fail(c, "fmi2SetupExperiment: stopTime %g is before startTime %g", stopTime,
                    startTime);
    c->start_time = startTime;
    c->stop_time = stopTime;
    c->stop_time_defined = stopTimeDefined ? 1 : 0;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component comp)
{
    CHECK_STATE("fmi2EnterInitializationMode", VS_INSTANTIATED)
    c->st.time = c->start_time;
    c->dirty = 1;
    c->fmi_state = VS_INIT_MODE;
    return fmi2OK;
}

fmi2Status fmi2ExitInitializationMode(fmi2Component comp)
{
    fmi2Status s;
    CHECK_STATE("fmi2ExitInitializationMode", VS_INIT_MODE)
    s = vs_initialize_model(c);
    if (s > fmi2Warning) {
        c->fmi_state = VS_ERROR;
        return fmi2Error;
    }
    c->fmi_state = VS_STEP_COMPLETE;
    vs_log(c, fmi2OK, VS_LOG_EVENTS, "initialized at t = %.17g", c->st.time);
    return s;
}

fmi2Status fmi2Terminate(fmi2Component comp)
{
    CHECK_STATE("fmi2Terminate", VS_STEP_COMPLETE | VS_STEP_FAILED | VS_STEP_CANCELED)
    c->fmi_state = VS_TERMINATED;
    vs_log(c, fmi2OK, VS_LOG_EVENTS, "terminated at t = %.17g", c->st.time);
    return fmi2OK;
}

fmi2Status fmi2Reset(fmi2Component comp)
{
    CHECK_STATE("fmi2Reset", MASK_RESET)
    vs_release_model(c);
    set_start_values(c);
    c->fmi_state = VS_INSTANTIATED;
    vs_log(c, fmi2OK, VS_LOG_EVENTS, "reset to the start values");
    return fmi2OK;
}

/* ---- getting and setting values ------------------------------------------ */

/* In initialisation mode, outputs are computed on demand from the values set. */
static fmi2Status refresh(VsInstance *c, const char *fn)
{
    if (c->fmi_state == VS_INIT_MODE && c->dirty) {
        if (vs_initialize_model(c) > fmi2Warning)
            return vs_fail(c, "%s: cannot compute the initial values (see the previous message)", fn);
    }
    return fmi2OK;
}

/* May the variable (causality, variability) be set in the current state? */
static int settable(const VsInstance *c, unsigned char caus, unsigned char var)
{
    if (var == VS_VAR_CONSTANT) return 0;
    if (c->fmi_state & (VS_INSTANTIATED | VS_INIT_MODE))
        return caus == VS_CAUS_INPUT || caus == VS_CAUS_PARAMETER;
    /* stepComplete: inputs and tunable parameters */
    return caus == VS_CAUS_INPUT || (caus == VS_CAUS_PARAMETER && var == VS_VAR_TUNABLE);
}

/* Values set before initialisation is complete invalidate the model's
 * initial values and resources; inputs and tunable parameters set while
 * stepping are read by the model directly and do not. */
static void mark_dirty(VsInstance *c, size_t nvr)
{
    if (nvr > 0 && (c->fmi_state & (VS_INSTANTIATED | VS_INIT_MODE))) c->dirty = 1;
}

static const char *caus_name(unsigned char caus)
{
    static const char *const names[] = {"parameter", "calculatedParameter", "input",
                                        "output", "local", "independent"};
    return caus < 6 ? names[caus] : "?";
}

/* Common checks of a set: state, array pointers, references and causality. */
static fmi2Status check_set(VsInstance *c, const char *fn, const fmi2ValueReference vr[],
                            size_t nvr, const void *value, size_t n, const VsVarTable *t)
{
    size_t k;
    CHECK_ARRAY(fn, vr, nvr)
    CHECK_ARRAY(fn, value, nvr)
    for (k = 0; k < nvr; k++) {
        if (vr[k] >= n)
            return vs_fail(c, "%s: unknown value reference %u (the model has %u)", fn,
                        (unsigned)vr[k], (unsigned)n);
        if (!settable(c, t->causality[vr[k]], t->variability[vr[k]]))
            return vs_fail(c, "%s: %s \"%s\" cannot be set in state %s", fn,
                        caus_name(t->causality[vr[k]]), t->name[vr[k]],
                        state_name(c->fmi_state));
    }
    return fmi2OK;
}

static fmi2Status check_get(VsInstance *c, const char *fn, const fmi2ValueReference vr[],
                            size_t nvr, const void *value, size_t n)
{
    size_t k;
    CHECK_ARRAY(fn, vr, nvr)
    CHECK_ARRAY(fn, value, nvr)
    for (k = 0; k < nvr; k++)
        if (vr[k] >= n)
            return vs_fail(c, "%s: unknown value reference %u (the model has %u)", fn,
                        (unsigned)vr[k], (unsigned)n);
    return refresh(c, fn);
}

/* The four getters differ only in the value type and the array they read. */
#define VS_DEFINE_GETTER(fn, ctype, array, count)                                          \
    fmi2Status fn(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr,          \
                  ctype value[])                                                          \
    {                                                                                     \
        size_t k;                                                                         \
        CHECK_STATE(#fn, MASK_GET)                                                        \
        if (check_get(c, #fn, vr, nvr, value, count) != fmi2OK) return fmi2Error;         \
        for (k = 0; k < nvr; k++) value[k] = c->st.array[vr[k]];                          \
        return fmi2OK;                                                                    \
    }

VS_DEFINE_GETTER(fmi2GetReal, fmi2Real, r, VS_NR)
VS_DEFINE_GETTER(fmi2GetInteger, fmi2Integer, i, VS_NI)
VS_DEFINE_GETTER(fmi2GetBoolean, fmi2Boolean, b, VS_NB)
VS_DEFINE_GETTER(fmi2GetString, fmi2String, s, VS_NS)

fmi2Status fmi2SetReal(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr,
                       const fmi2Real value[])
{
    size_t k;
    CHECK_STATE("fmi2SetReal", MASK_SET)
    if (check_set(c, "fmi2SetReal", vr, nvr, value, VS_NR, &vs_real_vars) != fmi2OK)
        return fmi2Error;
    for (k = 0; k < nvr; k++)
        if (!isfinite(value[k]))
            return vs_fail(c, "fmi2SetReal: %s \"%s\" = %g is not a finite number",
                        caus_name(vs_real_vars.causality[vr[k]]), vs_real_vars.name[vr[k]],
                        value[k]);
    for (k = 0; k < nvr; k++) c->st.r[vr[k]] = value[k];
    mark_dirty(c, nvr);
    return fmi2OK;
}

fmi2Status fmi2SetInteger(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr,
                          const fmi2Integer value[])
{
    size_t k;
    CHECK_STATE("fmi2SetInteger", MASK_SET)
    if (check_set(c, "fmi2SetInteger", vr, nvr, value, VS_NI, &vs_int_vars) != fmi2OK)
        return fmi2Error;
    for (k = 0; k < nvr; k++) c->st.i[vr[k]] = value[k];
    mark_dirty(c, nvr);
    return fmi2OK;
}

fmi2Status fmi2SetBoolean(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr,
                          const fmi2Boolean value[])
{
    size_t k;
    CHECK_STATE("fmi2SetBoolean", MASK_SET)
    if (check_set(c, "fmi2SetBoolean", vr, nvr, value, VS_NB, &vs_bool_vars) != fmi2OK)
        return fmi2Error;
    for (k = 0; k < nvr; k++) c->st.b[vr[k]] = value[k] ? fmi2True : fmi2False;
    mark_dirty(c, nvr);
    return fmi2OK;
}

fmi2Status fmi2SetString(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr,
                         const fmi2String value[])
{
    size_t k;
    CHECK_STATE("fmi2SetString", MASK_SET)
    if (check_set(c, "fmi2SetString", vr, nvr, value, VS_NS, &vs_string_vars) != fmi2OK)
        return fmi2Error;
    for (k = 0; k < nvr; k++) {
        if (!value[k])
            return vs_fail(c, "fmi2SetString: value of \"%s\" is NULL", vs_string_vars.name[vr[k]]);
        if (strlen(value[k]) >= VS_STRLEN)
            return vs_fail(c, "fmi2SetString: value of \"%s\" is longer than %d characters",
                        vs_string_vars.name[vr[k]], VS_STRLEN - 1);
    }
    for (k = 0; k < nvr; k++) {
        strncpy(c->st.s[vr[k]], value[k], VS_STRLEN - 1);
        c->st.s[vr[k]][VS_STRLEN - 1] = '\0';
    }
    mark_dirty(c, nvr);
    return fmi2OK;
}

/* ---- functions this FMU does not provide (capability flags say so) -------- */

fmi2Status fmi2GetDirectionalDerivative(fmi2Component comp, const fmi2ValueReference vUnknown[],
                                        size_t nUnknown, const fmi2ValueReference vKnown[],
                                        size_t nKnown, const fmi2Real dvKnown[],
                                        fmi2Real dvUnknown[])
{
    CHECK_STATE("fmi2GetDirectionalDerivative", MASK_GET)
    (void)vUnknown; (void)nUnknown; (void)vKnown; (void)nKnown; (void)dvKnown; (void)dvUnknown;
    return vs_fail(c, "fmi2GetDirectionalDerivative: not provided (providesDirectionalDerivative=false)");
}

fmi2Status fmi2SetRealInputDerivatives(fmi2Component comp, const fmi2ValueReference vr[],
                                       size_t nvr, const fmi2Integer order[],
                                       const fmi2Real value[])
{
    CHECK_STATE("fmi2SetRealInputDerivatives", MASK_SET)
    (void)vr; (void)nvr; (void)order; (void)value;
    return vs_fail(c, "fmi2SetRealInputDerivatives: not provided (canInterpolateInputs=false)");
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component comp, const fmi2ValueReference vr[],
                                        size_t nvr, const fmi2Integer order[], fmi2Real value[])
{
    CHECK_STATE("fmi2GetRealOutputDerivatives", MASK_GET)
    (void)vr; (void)nvr; (void)order; (void)value;
    return vs_fail(c, "fmi2GetRealOutputDerivatives: not provided (maxOutputDerivativeOrder=0)");
}

/* ---- stepping ------------------------------------------------------------- */

fmi2Status fmi2DoStep(fmi2Component comp, fmi2Real currentCommunicationPoint,
                      fmi2Real communicationStepSize, fmi2Boolean noSetFMUStatePriorToCurrentPoint)
{
    fmi2Status s;
    double t = currentCommunicationPoint, h = communicationStepSize;
    CHECK_STATE("fmi2DoStep", VS_STEP_COMPLETE)
    (void)noSetFMUStatePriorToCurrentPoint;
    if (!isfinite(h) || h <= 0.0)
        return vs_fail(c, "fmi2DoStep: communicationStepSize = %g must be > 0 and finite", h);
    if (!isfinite(t) || fabs(t - c->st.time) > 1e-9 * (fabs(t) + 1.0))
        return vs_fail(c, "fmi2DoStep: currentCommunicationPoint = %.17g is not the FMU's time %.17g",
                    t, c->st.time);
    if (c->stop_time_defined && t + h > c->stop_time + 1e-9 * (fabs(c->stop_time) + 1.0))
        return vs_fail(c, "fmi2DoStep: step to %.17g goes past stopTime %.17g", t + h,
                    c->stop_time);
    s = model_do_step(c, h);
    if (s > fmi2Warning) {
        vs_log(c, fmi2Error, VS_LOG_ERROR, "fmi2DoStep: step from t = %.17g failed", t);
        c->fmi_state = VS_ERROR;
        return fmi2Error;
    }
    c->st.time = t + h;
    return s;
}

fmi2Status fmi2CancelStep(fmi2Component comp)
{
    CHECK_STATE("fmi2CancelStep", VS_STEP_IN_PROGRESS)
    return vs_fail(c, "fmi2CancelStep: steps are synchronous, there is none to cancel");
}

static fmi2Status no_status(VsInstance *c, const char *fn, int kind)
{
    vs_log(c, fmi2Discard, VS_LOG_DISCARD, "%s: status kind %d is not provided (steps are synchronous)",
           fn, kind);
    return fmi2Discard;
}

fmi2Status fmi2GetStatus(fmi2Component comp, const fmi2StatusKind s, fmi2Status *value)
{
    CHECK_STATE("fmi2GetStatus", MASK_STATUS)
    (void)value;
    return no_status(c, "fmi2GetStatus", (int)s);
}

fmi2Status fmi2GetRealStatus(fmi2Component comp, const fmi2StatusKind s, fmi2Real *value)
{
    CHECK_STATE("fmi2GetRealStatus", MASK_STATUS)
    if (s == fmi2LastSuccessfulTime && value) {
        *value = c->st.time;
        return fmi2OK;
    }
    return no_status(c, "fmi2GetRealStatus", (int)s);
}

fmi2Status fmi2GetIntegerStatus(fmi2Component comp, const fmi2StatusKind s, fmi2Integer *value)
{
    CHECK_STATE("fmi2GetIntegerStatus", MASK_STATUS)
    (void)value;
    return no_status(c, "fmi2GetIntegerStatus", (int)s);
}

fmi2Status fmi2GetBooleanStatus(fmi2Component comp, const fmi2StatusKind s, fmi2Boolean *value)
{
    CHECK_STATE("fmi2GetBooleanStatus", MASK_STATUS)
    if (s == fmi2Terminated && value) {
        *value = fmi2False;
        return fmi2OK;
    }
    return no_status(c, "fmi2GetBooleanStatus", (int)s);
}

fmi2Status fmi2GetStringStatus(fmi2Component comp, const fmi2StatusKind s, fmi2String *value)
{
    CHECK_STATE("fmi2GetStringStatus", MASK_STATUS)
    (void)value;
    return no_status(c, "fmi2GetStringStatus", (int)s);
}
