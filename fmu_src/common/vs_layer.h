/*
 * vs_layer.h -- what the two files of the common FMI 2.0 layer share:
 * fmi2_layer.c (life cycle, state machine, get/set, stepping, logging) and
 * fmi2_state.c (FMU state snapshots and their serialisation).  Internal to
 * the layer: model code includes vs_fmu.h only.
 */
#ifndef VS_LAYER_H
#define VS_LAYER_H

#include "vs_fmu.h"

#if defined(__GNUC__)
#pragma GCC visibility push(hidden)
#endif

/* ---- states of the FMI 2.0 co-simulation state machine ------------------- */
enum {
    VS_INSTANTIATED = 1 << 0,
    VS_INIT_MODE = 1 << 1,
    VS_STEP_COMPLETE = 1 << 2,
    VS_STEP_IN_PROGRESS = 1 << 3,
    VS_STEP_FAILED = 1 << 4,
    VS_STEP_CANCELED = 1 << 5,
    VS_TERMINATED = 1 << 6,
    VS_ERROR = 1 << 7,
    VS_FATAL = 1 << 8
};

#define MASK_ANY (VS_INSTANTIATED | VS_INIT_MODE | VS_STEP_COMPLETE | VS_STEP_IN_PROGRESS | \
                  VS_STEP_FAILED | VS_STEP_CANCELED | VS_TERMINATED | VS_ERROR)
#define MASK_GET (VS_INIT_MODE | VS_STEP_COMPLETE | VS_STEP_FAILED | VS_STEP_CANCELED | \
                  VS_TERMINATED | VS_ERROR)
#define MASK_SET (VS_INSTANTIATED | VS_INIT_MODE | VS_STEP_COMPLETE)
#define MASK_FMU_STATE (VS_INSTANTIATED | VS_INIT_MODE | VS_STEP_COMPLETE | VS_STEP_FAILED | \
                        VS_STEP_CANCELED | VS_TERMINATED | VS_ERROR)
#define MASK_RESET (VS_INSTANTIATED | VS_INIT_MODE | VS_STEP_COMPLETE | VS_STEP_FAILED | \
                    VS_STEP_CANCELED | VS_TERMINATED | VS_ERROR)
#define MASK_STATUS (VS_STEP_COMPLETE | VS_STEP_IN_PROGRESS | VS_STEP_FAILED | VS_TERMINATED)

/* Log an error from the layer itself and move the instance to the error state. */
fmi2Status vs_fail(VsInstance *c, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 2, 3)))
#endif
    ;

/* Whether function `fn` may be called in the current state (logs and fails if not). */
int vs_allowed(VsInstance *c, const char *fn, int mask);

/* Check the parameters, then (re)initialise the model and its resources. */
fmi2Status vs_initialize_model(VsInstance *c);

/* Release the model's resources if it holds any. */
void vs_release_model(VsInstance *c);

/* The first lines of every fmi2 function: the instance and its state. */
#define CHECK_STATE(fn, mask)                                  \
    VsInstance *c = (VsInstance *)comp;                        \
    if (!c) return fmi2Error;                                  \
    if (!vs_allowed(c, fn, mask)) return fmi2Error;

#if defined(__GNUC__)
#pragma GCC visibility pop
#endif

#endif /* VS_LAYER_H */
