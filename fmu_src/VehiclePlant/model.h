/* VehiclePlant: the model's data (see vs_fmu.h for the contract). */
#ifndef VEHICLE_PLANT_MODEL_H
#define VEHICLE_PLANT_MODEL_H

#include "vs_numerics.h"
#include "plant_dyn.h"

#if defined(__GNUC__)
#pragma GCC visibility push(hidden)
#endif

/* The FMU state: plain data, copied verbatim by fmi2GetFMUstate. */
typedef struct {
    double x[PX_N];           /* continuous states, see plant_dyn.h */
    double road_prev[4];      /* road heights at the last communication point */
    double ws_filt[4];        /* wheel-speed sensor filter states (rad/s) */
    int held[4];              /* the brakes' stick-slip states (WHEEL_*, plant_step_events) */
    VsRng rng;                /* sensor noise */
} ModelState;

/* Derived from the parameters at initialisation. */
typedef struct {
    PlantParams p;
} ModelResources;

#if defined(__GNUC__)
#pragma GCC visibility pop
#endif

#endif /* VEHICLE_PLANT_MODEL_H */
