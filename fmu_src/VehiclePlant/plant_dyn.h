/*
 * plant_dyn.h -- equations of motion of the VehiclePlant (14 DOF + position).
 *
 * Axes ISO 8855: x forward, y left, z up; yaw, roll, pitch right-handed
 * about z, x, y (left turn, left side up, nose down are positive).
 * Corners i = 0..3 are fl, fr, rl, rr.  The reference point of the in-plane
 * motion (vx, vy, yaw) is the centre of gravity of the whole vehicle; the
 * sprung mass rolls about the roll axis (through the front and rear roll
 * centres) and pitches about the pitch centre; angles are small.
 *
 * How forces reach the body.  Each tyre force acts at its contact point on
 * the unsprung mass.  The links carry to the body the in-plane force less
 * the unsprung mass's own inertia, L = F - m_u a, along the line from the
 * contact point to the roll centre (lateral) and to the pitch centre
 * (longitudinal); the vertical component of that line force is the jacking
 * (geometric) load transfer, J = -L_y h_rc / y_i + L_x h_pc / (x_s - x_i),
 * felt by the body and, opposite, by the wheel.  The springs, anti-roll
 * bars and dampers carry the elastic part.  The unsprung masses' own
 * in-plane inertia, at wheel-centre height, is a couple reacted by the
 * links.  With these action-reaction pairs the whole-vehicle moment balance
 * holds, so in a steady turn the total lateral load transfer is
 *     sum over axles of (Fz_outer - Fz_inner) t / 2 = m ay h + m_s g e phi
 * (h: CoG height of the whole vehicle; the last term is the sideways shift
 * of the rolled sprung mass), and likewise for the longitudinal transfer.
 *
 * Road bank.  On a cross-slope of angle phi_b (positive when the road's left
 * edge is higher) gravity has the component -g sin(phi_b) along the road's y
 * axis and g cos(phi_b) into the road.  A uniform field acts on every mass as
 * an inertial acceleration does, so the equations above hold with the
 * kinematic ay replaced by ay + g sin(phi_b) (the lateral specific force)
 * wherever a mass's own inertia enters (the lateral/roll solve, the link
 * forces, the jacking), and with g cos(phi_b) for the vertical loads.  In a
 * steady state on a bank the load-transfer balance above thus reads
 * m (ay + g sin(phi_b)) h + m_s g cos(phi_b) e phi.
 *
 * Effective rolling radius (Pacejka, MF 6.1).  The wheel's longitudinal slip
 * velocity is omega R_e - Vx with
 *     R_e = R_0 - rho_0 (D_reff atan(B_reff rho_n) + F_reff rho_n),
 * rho the tyre's vertical deflection (from the unsprung mass's state and the
 * road), rho_0 = F_z0 / C_z its value at the tyre's nominal load and
 * rho_n = rho / rho_0.  R_0 is set per wheel so that R_e at the corner's
 * static load equals the rolling_radius_* parameter; the lever of the tyre's
 * longitudinal force on the wheel stays that radius.
 *
 * Tyre slip at low speed.  The slips are the relaxation-length deflections
 * u / sigma; at speed the term |Vx| u relaxes them within sigma / |Vx|, but as
 * the car stops a sliding tyre's slip (kappa near -1 for a locked wheel: a
 * deflection of 150 mm at sigma_x 0.15 m) would stay stored and spring the car
 * back.  A contact patch at rest carries the deflection of its force, no more:
 * below tyre_low_speed, once the patch's slip velocity (its magnitude) is below
 * REST_SPEED, a combined slip beyond its force peak is scaled back, direction
 * kept, to the slip of the rising branch with the same force (plant_step_events,
 * tyre_rest_slips; a sliding tyre keeps its slip and its sliding force).
 *
 * Brakes.  The brake is Coulomb friction: its full torque against the spin, and
 * at zero spin against the other torques up to its own; the brakes stick
 * (Karnopp): a braked wheel inside hold_speed, or whose spin changed sign in a
 * step, is held at zero spin while the brake can supply the torque that holds it
 * (drive - R Fx, the tyre's force with the wheel at rest), and slips again when
 * it cannot (plant_step_events, between RK4 steps).  A wheel that slipped sticks
 * again inside the band only once its brake holds it with the margin RESTICK
 * (0.9; none if its spin changed sign in the step), and is free again outside
 * it.  The brake's direction in an RK4 step is the sign of the spin at its start
 * (plant_brake_directions).  A wheel locked at speed by a brake torque beyond its
 * tyre's is so held at zero.  The rolling resistance fades to zero below
 * omega_reg (a smooth stop inside the RK4 stability region); with the stick off
 * (hold_speed 0) the brake fades with it, a viscous brake.
 */
#ifndef PLANT_DYN_H
#define PLANT_DYN_H

#include "vs_damper.h"
#include "plant_tyre.h"

#if defined(__GNUC__)
#pragma GCC visibility push(hidden)
#endif

/* State vector. */
enum {
    X_VX = 0, X_VY, X_R,          /* body in-plane velocity (m/s) and yaw rate (rad/s) */
    X_PHI, X_P,                   /* roll angle, roll rate */
    X_THETA, X_Q,                 /* pitch angle, pitch rate */
    X_Z, X_W,                     /* heave of the sprung CoG from static, its velocity */
    X_PSI, X_XG, X_YG,            /* yaw angle, global position of the CoG */
    X_OMEGA = 12,                 /* 4 wheel spins (rad/s) */
    X_ZU = 16,                    /* 4 unsprung vertical displacements from static (m) */
    X_ZUD = 20,                   /* their velocities */
    X_UX = 24,                    /* 4 longitudinal tyre deflections (m): kappa = u / sigma_x */
    X_UY = 28,                    /* 4 lateral tyre deflections (m): tan(alpha) = u / sigma_y */
    X_ID = 32,                    /* 4 actual damper currents (A) */
    PX_N = 36
};

/* Constants derived from the parameters at initialisation. */
typedef struct {
    double g;
    double m, ms, iz;             /* total mass, sprung mass, yaw inertia (whole vehicle) */
    double xs;                    /* sprung CoG x relative to the whole-vehicle CoG */
    double e_phi, e_theta;        /* sprung CoG height above the roll axis / pitch centre */
    double h_ra, h_pc;            /* roll-axis height under the sprung CoG, pitch-centre height */
    double den_phi, k_ay;         /* coupled lateral / roll solve (see plant_dyn.c) */
    double den_theta, k_ax;       /* coupled longitudinal / pitch solve */
    double i_theta;
    double xc[4], yc[4];          /* corner positions relative to the CoG */
    double xsc[4];                /* corner x relative to the sprung CoG */
    double mu[4], rad[4], iw[4];  /* unsprung mass, rolling radius, wheel spin inertia */
    double hrc[4];                /* roll-centre height of the corner's axle */
    double jy[4], jx[4];          /* jacking factors -h_rc / y_i and h_pc / (x_s - x_i) */
    double ks[4];                 /* spring wheel rates */
    double karb[2];               /* anti-roll bar wheel rates K / t^2, front and rear */
    double kbs, travel_c, travel_r;
    double kt, ct;                /* tyre vertical stiffness and damping */
    double fz0[4], d0[4];         /* static normal forces and tyre deflections */
    TyreParams tyre[2];           /* front, rear */
    double sigma_x, sigma_y;      /* relaxation lengths */
    double v_low;                 /* low-speed damping: below this speed (0: none) */
    double tau_low_x, tau_low_y;  /* its damping times, longitudinal and lateral */
    double r0[4];                 /* unloaded radius of the effective-rolling-radius law */
    double reff_b, reff_d, reff_f;/* its B_reff, D_reff, F_reff */
    double rho0;                  /* tyre deflection at the nominal load F_z0 / C_z */
    double f_roll;                /* rolling-resistance coefficient */
    double k_drag;                /* 0.5 rho Cd A */
    double omega_reg;             /* brake / rolling-resistance fade speed */
    double hold_speed;            /* a braked wheel slower than this sticks (0: never) */
    double tau_damp, damp_scale;
    VsDamperMap damper;
} PlantParams;

/* Inputs held over one communication step (and what is derived from them). */
typedef struct {
    double t0;                    /* start time of the step */
    double cos_d, sin_d;          /* front road-wheel angle */
    double drive[4];              /* drive torque per wheel */
    double brake[4];              /* brake torque magnitude per wheel */
    double omega_reg[4];          /* fade speed used for each wheel this step */
    double road0[4], road_rate[4];/* road height at t0 and its rate over the step */
    double mu_road[4];
    double i_cmd[4];              /* damper current command (clipped) */
    double sin_bank, cos_bank;    /* road bank (cross-slope) angle, left edge higher positive */
    double brake_dir[4];          /* the Coulomb brake's direction in an RK4 step: the sign of the spin
                                   * at its start (0: at rest), so that no stage inside the step sees
                                   * the brake flip (plant_step_events then catches the crossing) */
    int held[4];                  /* WHEEL_*: the brake's stick-slip state, updated between RK4 steps */
} PlantInputs;

/* The brake's stick-slip state of a wheel (PlantInputs.held). */
enum {
    WHEEL_FREE = 0,               /* turning; sticks when braked and at rest, if its brake holds it */
    WHEEL_HELD = 1,               /* held at zero spin by its brake */
    WHEEL_SLIPPED = 2             /* slipped out of a hold: sticks again, inside the band, only with
                                   * the margin RESTICK unless its spin changed sign in the step (no
                                   * stick-slip chatter) */
};

/* By-products of an evaluation, for the outputs. */
typedef struct {
    double ax, ay;                /* kinematic accelerations of the CoG */
    double rdot, pdot, qdot, wdot;
    double zudd[4];
    double fz[4], fxw[4], fyw[4], kappa[4], tan_alpha[4];
    double r_eff[4];              /* effective rolling radius */
    double low[4];                /* weight of the tyre's low-speed damping */
    double slip_velocity_x[4], slip_velocity_y[4];   /* of the contact patch over the road, wheel frame */
    double stroke[4], stroke_vel[4], f_damp[4];
} PlantAux;

typedef struct {
    const PlantParams *p;
    const PlantInputs *u;
} PlantCtx;

/* Effective rolling radius of corner i at the tyre deflection defl (m). */
double plant_effective_radius(const PlantParams *p, int i, double defl);

/* dx = f(t, x); aux (may be NULL) receives the by-products. */
void plant_eval(const PlantParams *p, const PlantInputs *u, double t, const double *x, double *dx,
                PlantAux *aux);

/* The discrete events after an internal step to time t (omega_before: the wheel spins at its
 * start).  (1) Contact patches come to rest: below tyre_low_speed (v_low), a patch whose slip
 * velocity is below REST_SPEED has a combined slip beyond its force peak scaled back to the rising
 * branch with the same force (tyre_rest_slips). (2) The brakes' stick-slip (Karnopp): a braked
 * wheel inside the stick band (hold_speed) or whose spin changed sign in the step sticks when
 * its brake can supply its holding torque (drive - R Fx, the tyre's force with the wheel at rest):
 * its spin is set to 0 and held (WHEEL_HELD).  A held wheel slips when that torque exceeds the
 * brake torque (WHEEL_SLIPPED: it sticks again inside the band only with the margin RESTICK, 0.9,
 * unless its spin changed sign in the step, and is WHEEL_FREE outside the band) or when the brake
 * is released (WHEEL_FREE). */
void plant_step_events(const PlantParams *p, PlantInputs *u, double t, double *x, const double *omega_before);

/* The Coulomb brakes' directions for the next RK4 step (u->brake_dir): the signs of the wheel
 * spins in x, 0 at rest. */
void plant_brake_directions(PlantInputs *u, const double *x);

/* vs_deriv_fn adapter: ctx is a PlantCtx. */
void plant_deriv(void *ctx, double t, const double *x, double *dx);

#if defined(__GNUC__)
#pragma GCC visibility pop
#endif

#endif /* PLANT_DYN_H */
