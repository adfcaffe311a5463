/* SkyhookController: the model's data (see vs_fmu.h for the contract). */
#ifndef SKYHOOK_CONTROLLER_MODEL_H
#define SKYHOOK_CONTROLLER_MODEL_H

#include "vs_damper.h"

#if defined(__GNUC__)
#pragma GCC visibility push(hidden)
#endif

/* Corners in the order fl, fr, rl, rr.  The damper map and the allocation are
 * derived from the parameters at initialisation; being plain data they live in
 * the state, so a restored FMU state carries them even where the FMI layer
 * does not rebuild the resources. */
typedef struct {
    VsDamperMap map;                          /* the plant's damper map (vs_damper) */
    double alloc[4][3];                       /* pseudo-inverse of the geometry: corner force from
                                                 (F_heave, M_roll, M_pitch) */
    double current_lo, current_hi;            /* command limits */
    double heave_vel, roll_rate, pitch_rate; /* five-accelerometer estimate (leaky integrators) */
    double external_prev[3];                  /* mode 2: external velocities at the previous update */
    double external_band[3];                  /* mode 2: them high-passed (external_highpass) */
    int external_started;                     /* mode 2: the high-pass has taken its first step */
    double stroke_prev[4];                    /* strokes at the previous update */
    double stroke_vel[4];                     /* filtered derivative of the strokes, or the tracker's */
    double stroke_est[4];                     /* the tracker's strokes */
    double stroke_vel_front[2];               /* mode 1: complementary front stroke velocities */
    double current[4];                        /* last command, for the rate limit */
    double vel_prev[3];                       /* modal velocities used at the previous update */
    double modal_acc[3];                      /* their filtered derivative (ADD term) */
    double vel_filtered[3];                   /* their low-passed values (skyhook term) */
    double stroke_vel_prev[4];                /* stroke velocities at the previous update (lead) */
    double stroke_envelope[4];                /* peak hold of the predicted stroke speeds */
    double stroke_mean_square[4];             /* lagged squared stroke velocities (impact detection) */
    double impact_weight;                     /* the lag's total weight of the samples seen */
    double impact_hold;                       /* time left of the impact gains [s] */
} ModelState;

typedef struct {
    int unused;
} ModelResources;

#if defined(__GNUC__)
#pragma GCC visibility pop
#endif

#endif
