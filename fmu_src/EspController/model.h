/* EspController: the model's data (see vs_fmu.h for the contract). */
#ifndef ESP_CONTROLLER_MODEL_H
#define ESP_CONTROLLER_MODEL_H

#if defined(__GNUC__)
#pragma GCC visibility push(hidden)
#endif

/* Bits of the fault_code output. */
enum { ESP_FAULT_RANGE = 1, ESP_FAULT_STUCK = 2, ESP_FAULT_RESIDUAL = 4, ESP_FAULT_QUALIFIER = 8, ESP_FAULT_NOISE = 16, ESP_FAULT_JUMP = 32, ESP_FAULT_GAIN = 64 };

typedef struct {
    /* yaw-moment controller */
    int active;               /* hysteresis state */
    double r_ref;             /* lagged reference yaw rate, rad/s */
    double integral;          /* integral of the yaw-rate error beyond the dead band, rad */
    int stability_braking;    /* a wheel was braked by the controller at the last update */
    int last_limp_home;       /* limp_home at the last update (controller reset on the switch) */
    /* last finite inputs (the FMI layer refuses NaN, but a model never trusts its inputs) */
    double last_sensor, last_virtual;
    /* sensor monitor */
    double debounce;          /* up/down counter, s, in [0, debounce_time] */
    int fault;                /* debounced fault */
    int latched;              /* limp-home latch */
    double stuck_anchor;      /* sensor value the stuck check compares with */
    double ref_min, ref_max;  /* range of the reference signal since the anchor was set */
    int anchored;
    double kinematic_hold;    /* time left before the kinematic reference is trusted again, s */
    double hard_hold;         /* the same for braking, anti-lock or |ay| beyond kinematic_ay_max, s */
    int kinematic_bias;       /* while the kinematic reference is not trusted after stability braking of one rear wheel:
                                 +1 the rear left (the kinematic yaw rate reads high), -1 the rear right, 0 unknown */
    double virtual_hold;      /* time left before yaw_rate_virtual is a reference again (valid for long enough), s */
    double ay_activity;       /* decaying peak hold of |d/dt of the lagged ay|, m/s3 */
    double ay_filtered;       /* ay_sensor through the lag ay_activity_filter_time, m/s2 */
    double kinematic_noise;   /* lagged steps of the kinematic yaw rate beyond yaw_acceleration_max h, rad/s */
    double previous_kinematic; /* kinematic yaw rate at the last update, rad/s */
    double residual_filtered[3]; /* sensor minus the virtual, kinematic and ay references, lagged */
    double noise;             /* lagged sample-to-sample steps beyond yaw_acceleration_max h */
    double previous_sensor;   /* the sensor at the last update (noise check) */
    int have_previous;
    /* jump check: a step of the sensor beyond jump_threshold in one sample, confirmed by the references */
    double previous_reference[3]; /* the virtual, the (uncorrected) kinematic and the ay references at the last update */
    int have_previous_reference;
    double jump_left;         /* time left in the confirmation window, s (0: no jump pending) */
    double jump_size;         /* the sensor's step that opened the window, rad/s */
    double jump_residual[3];  /* the sensor minus each reference, lagged, rad/s */
    double jump_residual_before[3]; /* the same just before the step, rad/s */
    int jump_usable[3];       /* the reference was trusted at the step and did not step itself */
    double ay_previous;       /* ay_sensor at the last update */
    double ay_frozen_time;    /* how long ay_sensor has not changed at all, s */
    double gain_filtered[3];  /* gain check: the sensor, ay / v and the virtual sensor, lagged, rad/s */
    double gain_transient_filtered[3]; /* transient gain check: the sensor, the front kinematic yaw rate and
                                          the virtual sensor, lagged, rad/s */
    /* anti-lock braking: the share of each wheel's brake torque let through, in [0, 1] */
    double abs_gain[4];
    double abs_reference_speed; /* the speed the anti-lock braking takes the slips against, m/s */
    int abs_active[4];        /* release phase of the wheel (slip beyond abs_slip_release) */
    int abs_cycled[2];        /* a front wheel has been released by the anti-lock braking since the driver began to brake */
    int gma_wheel;            /* yaw-moment build-up delay: the front wheel whose driver torque is limited (0 fl, 1 fr), -1 none */
    double gma_limit;         /* its limit, rising at abs_gma_rate, N.m */
    int split_friction;       /* the yaw-moment build-up delay began since the driver began to brake */
    double split_age;         /* time since split friction was found, s */
    int split_side;           /* then: +1 the left front wheel was the high-friction one (the car yaws left), -1 the right */
    int stability_front;      /* the stability control braked a front wheel at the last update */
    int stability_rear;       /* the stability control braked a rear wheel at the last update */
    double rear_free_time;    /* braked-axle kinematic: how long the rear wheels have rolled freely, s */
    double front_free_time;   /* ... and the front wheels, s */
    double braked_axle_hold[2]; /* time left to use the rear (0) or front (1) kinematic yaw rate, s */
    /* traction control */
    double asr_integral;      /* integral of the drive slip beyond asr_slip_target, s */
    double asr_brake_integral[2]; /* per driven (front) wheel: integral of its slip beyond asr_brake_slip, s */
} ModelState;

typedef struct {
    int unused;
} ModelResources;

#if defined(__GNUC__)
#pragma GCC visibility pop
#endif

#endif
