/*
 * vs_fmu.h -- the contract between the common FMI 2.0 co-simulation layer
 * (fmi2_layer.c) and the model code of one FMU (model.c).
 *
 * Each FMU folder in fmu_src/ holds:
 *   model.h  -- `ModelState` (plain data, no pointers: copied verbatim as the
 *               FMU state) and `ModelResources` (data owned by the instance and
 *               derived from parameters at initialisation, e.g. loaded tables;
 *               never copied into an FMU state).
 *   model.c  -- the four callbacks declared at the end of this file.
 * The build generates model_vars.h / model_vars.c from
 * modelDescription/<Model>.xml: value-reference defines (VR_<name>), the
 * variable counts, start values and the causality/variability tables, a C
 * enum per Enumeration type, VS_GROUP_<NAME> per shared parameter group, and
 * vs_check_parameters.  The value reference of a variable is its index in
 * the array of its type (an Enumeration is an Integer).
 */
#ifndef VS_FMU_H
#define VS_FMU_H

#include <stddef.h>
#include "fmi2Functions.h"
#include "model_vars.h"
#include "model.h"

#if defined(__GNUC__)
#pragma GCC visibility push(hidden)
#endif

#define VS_STRLEN 1024

typedef enum {
    VS_CAUS_PARAMETER = 0,
    VS_CAUS_CALCULATED_PARAMETER,
    VS_CAUS_INPUT,
    VS_CAUS_OUTPUT,
    VS_CAUS_LOCAL,
    VS_CAUS_INDEPENDENT
} VsCausality;

typedef enum {
    VS_VAR_CONSTANT = 0,
    VS_VAR_FIXED,
    VS_VAR_TUNABLE,
    VS_VAR_DISCRETE,
    VS_VAR_CONTINUOUS
} VsVariability;

/* Static description of one variable type (generated in model_vars.c). */
typedef struct {
    const char *const *name;
    const unsigned char *causality;
    const unsigned char *variability;
} VsVarTable;

extern const VsVarTable vs_real_vars, vs_int_vars, vs_bool_vars, vs_string_vars;
extern const fmi2Real vs_real_start[VS_NR + 1];
extern const fmi2Integer vs_int_start[VS_NI + 1];
extern const fmi2Boolean vs_bool_start[VS_NB + 1];
extern const char *const vs_string_start[VS_NS + 1];

/* Everything that makes up the FMU state: copied by fmi2GetFMUstate. */
typedef struct {
    fmi2Real time;
    fmi2Real r[VS_NR + 1];
    fmi2Integer i[VS_NI + 1];
    fmi2Boolean b[VS_NB + 1];
    char s[VS_NS + 1][VS_STRLEN];
    ModelState m;
} VsState;

typedef struct VsInstance {
    VsState st;
    ModelResources res;
    /* book-keeping of the layer (not part of the FMU state) */
    int fmi_state;                 /* one of the VS_STATE_* bits */
    int resources_ready;           /* model_initialize succeeded */
    int dirty;                     /* a value was set since the last model_initialize */
    fmi2Real start_time, stop_time;
    int stop_time_defined;
    fmi2Boolean logging_on;
    unsigned log_mask;             /* enabled log categories */
    char *instance_name;
    char *resource_dir;            /* local path from fmuResourceLocation, or NULL */
    fmi2CallbackFunctions cb;
} VsInstance;

/* Access to variables by name, from model code: R(vx) = the Real "vx". */
#define R(name) (c->st.r[VR_##name])
#define I(name) (c->st.i[VR_##name])
#define B(name) (c->st.b[VR_##name])
#define S(name) (c->st.s[VR_##name])
#define M (c->st.m)

/* Logging: category is one of the standard FMI categories below.  vs_error
 * logs under logStatusError and returns fmi2Error, so model code can write
 *     return vs_error(c, "parameter mass = %g must be > 0", R(mass));   */
#define VS_LOG_EVENTS  "logEvents"
#define VS_LOG_WARNING "logStatusWarning"
#define VS_LOG_DISCARD "logStatusDiscard"
#define VS_LOG_ERROR   "logStatusError"
#define VS_LOG_FATAL   "logStatusFatal"
#define VS_LOG_PENDING "logStatusPending"
#define VS_LOG_ALL     "logAll"

void vs_log(VsInstance *c, fmi2Status status, const char *category, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 4, 5)))
#endif
    ;
fmi2Status vs_error(VsInstance *c, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 2, 3)))
#endif
    ;

/* --- callbacks every model.c implements --------------------------------- */

/* Called when the instance leaves initialisation mode, and whenever a
 * calculated output is read in initialisation mode after a set.  Must be
 * idempotent: (re)derive resources from parameters (release old ones first),
 * check parameters (return vs_error(...) on a bad one), set ModelState to
 * the initial state and compute the outputs at st.time. */
fmi2Status model_initialize(VsInstance *c);

/* Advance from st.time to st.time + h (h > 0), inputs held constant, and
 * compute the outputs at the new time.  The layer updates st.time after a
 * successful return.  Returning fmi2Error leaves the instance in the error
 * state; log the reason with vs_error. */
fmi2Status model_do_step(VsInstance *c, fmi2Real h);

/* Free whatever model_initialize allocated into c->res.  Safe to call twice. */
void model_release(VsInstance *c);

/* Generated in model_vars.c from the model description: the declared ranges
 * (min/max; minExclusive/maxExclusive make a bound strict) and Enumeration
 * items of the parameters, and finiteness of every Real parameter.  The layer
 * calls it before model_initialize, so model code only checks what the model
 * description cannot say (relations between parameters). */
fmi2Status vs_check_parameters(VsInstance *c);

#ifdef VS_MODEL_INSTANTIATE
/* Optional (a model.h defining VS_MODEL_INSTANTIATE): load what the instance
 * needs for its whole life (e.g. resources) in fmi2Instantiate, which returns
 * NULL when this fails; model_free_instance releases it in fmi2FreeInstance. */
fmi2Status model_instantiate(VsInstance *c);
void model_free_instance(VsInstance *c);
#endif

/* Resolve a file name given as a String parameter: absolute paths are kept,
 * relative ones are looked up in the FMU's resources folder.  Writes into
 * out (size VS_STRLEN); returns 0 on success. */
int vs_resolve_path(const VsInstance *c, const char *name, char *out);

#if defined(__GNUC__)
#pragma GCC visibility pop
#endif

#endif /* VS_FMU_H */
