/* FaultInjector: the model's data (see vs_fmu.h for the contract). */
#ifndef FAULT_INJECTOR_MODEL_H
#define FAULT_INJECTOR_MODEL_H

#include "vs_numerics.h"

#if defined(__GNUC__)
#pragma GCC visibility push(hidden)
#endif

/* History kept for the delay fault: one sample per communication point. */
#define FI_HISTORY 4096

typedef struct {
    VsRng rng;
    double last_healthy;        /* last input seen while the fault was inactive */
    double hist_t[FI_HISTORY];  /* ring buffer of (time, input) */
    double hist_u[FI_HISTORY];
    int hist_head, hist_len;
    int delay_warned;
} ModelState;

typedef struct {
    int unused;
} ModelResources;

#if defined(__GNUC__)
#pragma GCC visibility pop
#endif

#endif
