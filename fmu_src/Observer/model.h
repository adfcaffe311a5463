/* Observer: an identified virtual sensor (YawRateObserver, ModalVelocityObserver).
 * The model data (see vs_fmu.h for the contract): the engine's state, and the
 * program loaded from resources/observer.bin at instantiation. */
#ifndef OBSERVER_MODEL_H
#define OBSERVER_MODEL_H

#include "obs_engine.h"

#if defined(__GNUC__)
#pragma GCC visibility push(hidden)
#endif

/* The layer calls model_instantiate / model_free_instance (vs_fmu.h). */
#define VS_MODEL_INSTANTIATE 1

#define OBS_RESOURCE "observer.bin"

typedef struct {
    ObsState obs;
    double t0;            /* time of sample 0 */
    long long samples;    /* index of the last sample computed */
} ModelState;

typedef struct {
    ObsProgram prog;
} ModelResources;

#if defined(__GNUC__)
#pragma GCC visibility pop
#endif

#endif
