/*
 * VehiclePlant: a 14-DOF front-wheel-drive compact car (the equations are in
 * plant_dyn.c, the tyre in plant_tyre.c, the damper map in vs_damper.c).
 * This file checks the parameters, derives the model constants, starts the
 * car in static equilibrium, steps it with the fixed internal RK4 step and
 * samples the sensors at every communication point.
 */
#include <math.h>
#include <string.h>
#include "vs_fmu.h"

#if defined(__GNUC__)
#pragma GCC visibility push(hidden)
#endif

#define GRAVITY 9.80665
#define BODY_ANGLE_LIMIT 0.5          /* rad, validity of the small-angle body model */
#define CORNER_VRS(n) { VR_##n##_fl, VR_##n##_fr, VR_##n##_rl, VR_##n##_rr }

/* ---- parameter checks ---------------------------------------------------- */

/* The ranges of the parameters are declared in modelDescription/VehiclePlant.xml
 * (min/max, strict with minExclusive/maxExclusive) and checked by the generated
 * vs_check_parameters before model_initialize; here only what a range cannot say. */

static fmi2Status bad_param(VsInstance *c, int vr, const char *rule)
{
    return vs_error(c, "parameter %s = %g %s", vs_real_vars.name[vr], c->st.r[vr], rule);
}

static fmi2Status check_rules(VsInstance *c)
{
    int vr;
    for (vr = 0; vr < VS_NR; vr++) {          /* every Real parameter and input is finite */
        int caus = vs_real_vars.causality[vr];
        if ((caus == VS_CAUS_PARAMETER || caus == VS_CAUS_INPUT) && !isfinite(c->st.r[vr]))
            return bad_param(c, vr, "must be finite");
    }
    if (!(R(cog_to_front_axle) > 0.0 && R(cog_to_front_axle) < R(wheelbase)))
        return vs_error(c, "parameter cog_to_front_axle = %g must lie strictly between 0 and wheelbase = %g",
                        R(cog_to_front_axle), R(wheelbase));
    return fmi2OK;
}

/* ---- derived constants ----------------------------------------------------- */

static fmi2Status setup_damper(VsInstance *c, VsDamperMap *d)
{
    static const int vr[VS_GROUP_DAMPER_MAP_N] = VS_GROUP_DAMPER_MAP;
    const char *rule = "";
    int bad = vs_damper_load(d, c->st.r, vr, &rule);
    if (bad >= 0)
        return vs_error(c, "parameter %s = %g is invalid in the damper map %s", vs_real_vars.name[vr[bad]],
                        c->st.r[vr[bad]], rule);
    return fmi2OK;
}

static void setup_tyre(TyreParams *t, VsInstance *c, double mu_y, double c_alpha)
{
    t->fz0 = R(tyre_nominal_load);
    t->mu_y = mu_y;
    t->mu_x = mu_y * R(tyre_friction_longitudinal_ratio);
    t->k_mu = R(tyre_friction_load_sensitivity);
    t->c_alpha = c_alpha;
    t->k_c = R(tyre_cornering_stiffness_load_sensitivity);
    t->c_kappa = R(tyre_slip_stiffness);
    t->cy = R(tyre_shape_lateral);
    t->ey = R(tyre_curvature_lateral);
    t->cx = R(tyre_shape_longitudinal);
    t->ex = R(tyre_curvature_longitudinal);
    tyre_setup(t);
}

/* Geometry and masses.  x is forward from the whole-vehicle CoG; the unsprung
 * masses sit at the axles at wheel-centre height, so the sprung CoG follows
 * from   m a = ms a_s + 2 mu_r L   and   m h = ms h_s + sum mu_i R_i. */
static fmi2Status setup_geometry(VsInstance *c, PlantParams *p)
{
    const double L = R(wheelbase), a = R(cog_to_front_axle), b = L - a;
    const double tf = R(track_front), tr = R(track_rear), hpc = R(pitch_centre_height);
    const double muf = R(unsprung_mass_front), mur = R(unsprung_mass_rear);
    const double rad[4] = {R(rolling_radius_fl), R(rolling_radius_fr), R(rolling_radius_rl),
                           R(rolling_radius_rr)};
    double a_s, h_s, sum_mur = 0.0;
    int i;
    p->g = GRAVITY;
    p->m = R(mass);
    p->ms = p->m - 2.0 * muf - 2.0 * mur;
    if (!(p->ms > 0.0))
        return vs_error(c, "parameter mass = %g must exceed the unsprung masses 2*(%g + %g)", p->m, muf, mur);
    p->iz = R(yaw_inertia);
    a_s = (p->m * a - 2.0 * mur * L) / p->ms;
    if (!(a_s > 0.0 && a_s < L))
        return vs_error(c, "parameter cog_to_front_axle = %g puts the sprung-mass CoG outside the "
                        "wheelbase (%g m behind the front axle)", a, a_s);
    p->xs = a - a_s;
    for (i = 0; i < 4; i++) {
        const int front = i < 2, left = (i & 1) == 0;
        p->xc[i] = front ? a : -b;
        p->yc[i] = (front ? tf : tr) * (left ? 0.5 : -0.5);
        p->xsc[i] = p->xc[i] - p->xs;
        p->mu[i] = front ? muf : mur;
        p->rad[i] = rad[i];
        p->iw[i] = front ? R(wheel_inertia_front) : R(wheel_inertia_rear);
        p->hrc[i] = front ? R(roll_centre_height_front) : R(roll_centre_height_rear);
        p->ks[i] = front ? R(spring_stiffness_front) : R(spring_stiffness_rear);
        p->jy[i] = -p->hrc[i] / p->yc[i];
        p->jx[i] = hpc / (p->xs - p->xc[i]);
        sum_mur += p->mu[i] * rad[i];
    }
    h_s = (p->m * R(cog_height) - sum_mur) / p->ms;
    if (!(h_s > 0.0))
        return vs_error(c, "parameter cog_height = %g is too low: the sprung-mass CoG would be at %g m",
                        R(cog_height), h_s);
    p->h_ra = R(roll_centre_height_front) + (R(roll_centre_height_rear) - R(roll_centre_height_front)) * a_s / L;
    p->h_pc = hpc;
    p->e_phi = h_s - p->h_ra;
    p->e_theta = h_s - hpc;
    p->karb[0] = R(anti_roll_stiffness_front) / (tf * tf);
    p->karb[1] = R(anti_roll_stiffness_rear) / (tr * tr);
    /* static equilibrium: springs carry the sprung mass, tyres everything */
    for (i = 0; i < 4; i++) {
        double fs0 = 0.5 * p->ms * p->g * (i < 2 ? (L - a_s) : a_s) / L;
        p->fz0[i] = fs0 + p->mu[i] * p->g;
        p->d0[i] = p->fz0[i] / R(tyre_vertical_stiffness);
    }
    R(sprung_mass) = p->ms;
    R(sprung_cog_height) = h_s;
    R(roll_axis_height) = p->h_ra;
    return fmi2OK;
}

/* Coefficients of the two coupled 2x2 solves in plant_eval:
 *   m ay - ms e_phi pdot = sum Fy,     (Ix + ms e_phi^2) pdot = m0 + k_ay ay
 *   m ax + ms e_th qdot = sum Fx,      (Iy + ms e_th^2) qdot = n0 - k_ax ax
 * k_ay collects the ay terms of the roll moment: the sprung mass (ms e_phi),
 * the unsprung couples (mu R) and the lateral links' lever about the roll
 * axis (-mu (h_ra - h_rc)); k_ax the sprung mass and the unsprung couples. */
static fmi2Status setup_inertia(VsInstance *c, PlantParams *p)
{
    double sum_mur = 0.0, sum_mudh = 0.0, i_phi;
    int i;
    for (i = 0; i < 4; i++) {
        sum_mur += p->mu[i] * p->rad[i];
        sum_mudh += p->mu[i] * (p->h_ra - p->hrc[i]);
    }
    p->k_ay = p->ms * p->e_phi + sum_mur - sum_mudh;
    i_phi = R(roll_inertia) + p->ms * p->e_phi * p->e_phi;
    p->den_phi = i_phi - p->k_ay * p->ms * p->e_phi / p->m;
    p->k_ax = p->ms * p->e_theta + sum_mur;
    p->i_theta = R(pitch_inertia) + p->ms * p->e_theta * p->e_theta;
    p->den_theta = p->i_theta - p->k_ax * p->ms * p->e_theta / p->m;
    if (!(p->den_phi > 0.0))
        return vs_error(c, "parameter roll_inertia = %g is too small for this geometry", R(roll_inertia));
    if (!(p->den_theta > 0.0))
        return vs_error(c, "parameter pitch_inertia = %g is too small for this geometry", R(pitch_inertia));
    return fmi2OK;
}

/* Effective rolling radius law (plant_dyn.h): R_0 of each wheel such that
 * R_e at the corner's static deflection is its rolling_radius_* parameter. */
static fmi2Status setup_effective_radius(VsInstance *c, PlantParams *p)
{
    static const int vr_r0[4] = CORNER_VRS(unloaded_radius);
    int i;
    p->reff_b = R(tyre_effective_radius_b);
    p->reff_d = R(tyre_effective_radius_d);
    p->reff_f = R(tyre_effective_radius_f);
    p->rho0 = R(tyre_nominal_load) / p->kt;
    for (i = 0; i < 4; i++) {
        double rho = p->d0[i] / p->rho0;
        p->r0[i] = p->rad[i] + p->rho0 * (p->reff_d * atan(p->reff_b * rho) + p->reff_f * rho);
        c->st.r[vr_r0[i]] = p->r0[i];
        if (!(plant_effective_radius(p, i, 2.0 * p->d0[i]) > 0.5 * p->r0[i]))
            return vs_error(c, "parameters tyre_effective_radius_d = %g and tyre_effective_radius_f = %g "
                            "shrink the rolling radius by more than half at twice the static load",
                            p->reff_d, p->reff_f);
    }
    return fmi2OK;
}

/* The internal RK4 step must resolve the fastest dynamics: wheel hop on a
 * bump stop, and the wheel spin against the tyre's longitudinal relaxation
 * spring (omega^2 = R^2 C_kappa f / (Iw sigma_x), at up to 2.5 times the
 * nominal load).  RK4 is stable up to |lambda h| of about 2.8. */
static fmi2Status check_step(VsInstance *c, const PlantParams *p)
{
    double wmax = 0.0, spin2max = 0.0, w, spin2, damped;
    const char *what = "";
    int i;
    for (i = 0; i < 4; i++) {
        w = sqrt((p->kt + p->ks[i] + p->kbs + 2.0 * p->karb[i >> 1]) / p->mu[i]);
        if (w > wmax) { wmax = w; what = "wheel hop on the bump stop"; }
        spin2 = p->rad[i] * p->rad[i] * R(tyre_slip_stiffness) * 2.5 / (p->iw[i] * p->sigma_x);
        if (spin2 > spin2max) spin2max = spin2;
        w = sqrt(spin2);
        if (w > wmax) { wmax = w; what = "wheel spin on the tyre's longitudinal stiffness"; }
    }
    if (R(internal_step) * wmax > 1.0)
        return vs_error(c, "parameter internal_step = %g s is too large for the %s (%.0f rad/s): use <= %g s",
                        R(internal_step), what, wmax, 1.0 / wmax);
    /* the longitudinal low-speed damping adds a real eigenvalue tau_x w^2 of the wheel's spin at
     * standstill (RK4 is stable on the real axis up to about 2.78) */
    damped = p->v_low > 0.0 ? p->tau_low_x * spin2max : 0.0;
    if (R(internal_step) * damped > 2.5)
        return vs_error(c, "parameter tyre_low_speed_damping_longitudinal = %g s is too large for internal_step = "
                        "%g s (the wheel's spin damped at %.0f 1/s at standstill): use <= %g s", p->tau_low_x,
                        R(internal_step), damped, 2.5 / (R(internal_step) * spin2max));
    return fmi2OK;
}

static fmi2Status derive(VsInstance *c, PlantParams *p)
{
    fmi2Status s;
    if ((s = setup_geometry(c, p)) != fmi2OK) return s;
    if ((s = setup_inertia(c, p)) != fmi2OK) return s;
    if ((s = setup_damper(c, &p->damper)) != fmi2OK) return s;
    setup_tyre(&p->tyre[0], c, R(tyre_friction_front), R(tyre_cornering_stiffness_front));
    setup_tyre(&p->tyre[1], c, R(tyre_friction_rear), R(tyre_cornering_stiffness_rear));
    p->kbs = R(bump_stop_stiffness);
    p->travel_c = R(suspension_travel_compression);
    p->travel_r = R(suspension_travel_rebound);
    p->kt = R(tyre_vertical_stiffness);
    p->ct = R(tyre_vertical_damping);
    if ((s = setup_effective_radius(c, p)) != fmi2OK) return s;
    p->sigma_x = R(relaxation_length_longitudinal);
    p->sigma_y = R(relaxation_length_lateral);
    p->v_low = R(tyre_low_speed);
    p->tau_low_x = R(tyre_low_speed_damping_longitudinal);
    p->tau_low_y = R(tyre_low_speed_damping_lateral);
    p->f_roll = R(rolling_resistance);
    p->k_drag = 0.5 * R(air_density) * R(drag_area);
    p->omega_reg = R(brake_speed_threshold);
    p->hold_speed = R(brake_hold_speed);
    p->tau_damp = R(damper_time_constant);
    p->damp_scale = R(damper_force_scale);
    return check_step(c, p);
}

/* Single-track figures at the static loads, published as calculated parameters. */
static void single_track_figures(VsInstance *c, const PlantParams *p)
{
    const double L = R(wheelbase), a = R(cog_to_front_axle), b = L - a;
    double cf = tyre_cornering_stiffness(&p->tyre[0], p->fz0[0]) + tyre_cornering_stiffness(&p->tyre[0], p->fz0[1]);
    double cr = tyre_cornering_stiffness(&p->tyre[1], p->fz0[2]) + tyre_cornering_stiffness(&p->tyre[1], p->fz0[3]);
    R(static_normal_force_front) = p->fz0[0];
    R(static_normal_force_rear) = p->fz0[2];
    R(cornering_stiffness_front) = cf;
    R(cornering_stiffness_rear) = cr;
    R(understeer_gradient) = p->m / L * (b / cf - a / cr);
}

/* ---- inputs held over a step ----------------------------------------------- */

static void read_inputs(VsInstance *c, PlantInputs *u, double t0, double h)
{
    const PlantParams *p = &c->res.p;
    const int vr_brake[4] = CORNER_VRS(brake_torque), vr_road[4] = CORNER_VRS(road_height);
    const int vr_mu[4] = CORNER_VRS(friction), vr_cur[4] = CORNER_VRS(damper_current);
    double delta = R(steering_wheel_angle) / R(steering_ratio);
    int i;
    u->t0 = t0;
    u->cos_d = cos(delta);
    u->sin_d = sin(delta);
    u->sin_bank = sin(R(road_bank_angle));
    u->cos_bank = cos(R(road_bank_angle));
    for (i = 0; i < 4; i++) {
        double brake = c->st.r[vr_brake[i]], resist;
        u->drive[i] = i < 2 ? 0.5 * R(drive_torque) : 0.0;     /* open differential */
        u->brake[i] = brake > 0.0 ? brake : 0.0;
        /* fade speed: at least brake_speed_threshold, and wide enough that
         * the fade slope stays well inside the RK4 stability region */
        resist = u->brake[i] + p->f_roll * 2.0 * p->fz0[i] * p->rad[i];
        u->omega_reg[i] = vs_clamp(0.8 * resist * R(internal_step) / p->iw[i], p->omega_reg, 1e9);
        u->road0[i] = M.road_prev[i];
        u->road_rate[i] = h > 0.0 ? (c->st.r[vr_road[i]] - M.road_prev[i]) / h : 0.0;
        u->mu_road[i] = vs_clamp(c->st.r[vr_mu[i]], 0.01, 3.0);
        u->i_cmd[i] = vs_clamp(c->st.r[vr_cur[i]], p->damper.current_min, p->damper.current_max);
        u->held[i] = u->brake[i] > 0.0 ? M.held[i] : WHEEL_FREE;    /* released with the brake */
    }
    plant_brake_directions(u, M.x);     /* for the outputs before the first step too */
}

/* ---- outputs and sensors ---------------------------------------------------- */

#define SENSE(truth, s) sense(c, (truth), R(s##_noise), R(s##_bias), R(s##_quantum), R(s##_range))

static double sense(VsInstance *c, double truth, double noise, double bias, double quantum, double range)
{
    if (B(ideal_sensors)) return truth;
    return vs_sensor(truth, bias, noise, quantum, range, &M.rng);
}

/* Lateral specific force at a body-fixed point (x forward of the CoG, height
 * h): the kinematic ay + rdot x, less the roll lever (h - roll axis) pdot,
 * plus gravity along the sensor axis, tilted by the body roll on the road and
 * the road bank: g sin(roll + bank) (a car standing on a bank whose left edge
 * is higher reads +g sin(bank), and more as the body rolls down the slope). */
static double lateral_accel_at(const VsInstance *c, const PlantAux *a, double x, double h)
{
    const PlantParams *p = &c->res.p;
    const double L = R(wheelbase), xf = R(cog_to_front_axle);
    double h_axis = R(roll_centre_height_front) +
                    (R(roll_centre_height_rear) - R(roll_centre_height_front)) * (xf - x) / L;
    return a->ay + a->rdot * x - (h - h_axis) * a->pdot + p->g * sin(c->st.m.x[X_PHI] + R(road_bank_angle));
}

static void ground_truth(VsInstance *c, const PlantAux *a)
{
    static const int vr_fz[4] = CORNER_VRS(normal_force), vr_sv[4] = CORNER_VRS(suspension_velocity);
    static const int vr_st[4] = CORNER_VRS(suspension_stroke), vr_om[4] = CORNER_VRS(wheel_angular_velocity);
    static const int vr_k[4] = CORNER_VRS(slip_ratio), vr_al[4] = CORNER_VRS(slip_angle);
    static const int vr_fx[4] = CORNER_VRS(longitudinal_force), vr_fy[4] = CORNER_VRS(lateral_force);
    static const int vr_fd[4] = CORNER_VRS(damper_force), vr_id[4] = CORNER_VRS(damper_current_actual);
    static const int vr_re[4] = CORNER_VRS(effective_rolling_radius);
    const double *x = M.x;
    int i;
    R(vx) = x[X_VX];
    R(vy) = x[X_VY];
    R(yaw_rate) = x[X_R];
    R(sideslip) = atan2(x[X_VY], x[X_VX]);
    R(ax) = a->ax;
    R(ay) = a->ay;
    R(x) = x[X_XG];
    R(y) = x[X_YG];
    R(yaw) = x[X_PSI];
    R(roll) = x[X_PHI];
    R(pitch) = x[X_THETA];
    R(roll_rate) = x[X_P];
    R(pitch_rate) = x[X_Q];
    R(heave) = x[X_Z];
    R(heave_velocity) = x[X_W];
    R(road_wheel_angle) = R(steering_wheel_angle) / R(steering_ratio);
    for (i = 0; i < 4; i++) {
        c->st.r[vr_fz[i]] = a->fz[i];
        c->st.r[vr_sv[i]] = a->stroke_vel[i];
        c->st.r[vr_st[i]] = a->stroke[i];
        c->st.r[vr_om[i]] = x[X_OMEGA + i];
        c->st.r[vr_k[i]] = a->kappa[i];
        c->st.r[vr_al[i]] = atan(a->tan_alpha[i]);
        c->st.r[vr_fx[i]] = a->fxw[i];
        c->st.r[vr_fy[i]] = a->fyw[i];
        c->st.r[vr_fd[i]] = a->f_damp[i];
        c->st.r[vr_id[i]] = x[X_ID + i];
        c->st.r[vr_re[i]] = a->r_eff[i];
    }
}

/* ABS wheel speed: the ECU filter lag plus half the time between two teeth
 * (the speed is measured over one tooth period), capped at 0.2 s. */
static void wheel_speed_sensors(VsInstance *c, double h)
{
    static const int vr_ws[4] = CORNER_VRS(wheel_speed);
    int i;
    for (i = 0; i < 4; i++) {
        double om = M.x[X_OMEGA + i], tau = R(wheel_speed_sensor_lag);
        if (B(ideal_sensors)) {
            M.ws_filt[i] = om;
            c->st.r[vr_ws[i]] = om;
            continue;
        }
        if (I(wheel_speed_sensor_teeth) > 0)
            tau += fabs(om) * I(wheel_speed_sensor_teeth) > 3.14159265358979 / 0.2
                       ? 3.14159265358979 / (fabs(om) * I(wheel_speed_sensor_teeth)) : 0.2;
        M.ws_filt[i] = h > 0.0 ? vs_lag(M.ws_filt[i], om, tau, h) : om;
        c->st.r[vr_ws[i]] = SENSE(M.ws_filt[i], wheel_speed_sensor);
    }
}

static void sensors(VsInstance *c, const PlantAux *a, double h)
{
    static const int vr_ba[3] = {VR_body_accel_fl, VR_body_accel_fr, VR_body_accel_rl};
    static const int vr_stroke[4] = CORNER_VRS(stroke);
    const PlantParams *p = &c->res.p;
    const double ha = R(accelerometer_height);
    int i;
    wheel_speed_sensors(c, h);
    R(steering_wheel_angle_sensor) = SENSE(R(steering_wheel_angle), steering_wheel_angle_sensor);
    R(yaw_rate_sensor) = SENSE(M.x[X_R], yaw_rate_sensor);
    R(ay_sensor) = SENSE(lateral_accel_at(c, a, 0.0, ha), ay_sensor);
    R(ay_front_sensor) = SENSE(lateral_accel_at(c, a, p->xc[0] + R(ay_front_sensor_offset), ha), ay_front_sensor);
    R(ay_rear_sensor) = SENSE(lateral_accel_at(c, a, p->xc[2] + R(ay_rear_sensor_offset), ha), ay_rear_sensor);
    R(sideslip_sensor) = SENSE(atan2(M.x[X_VY], M.x[X_VX]), sideslip_sensor);
    for (i = 0; i < 3; i++) {   /* body corner: heave - (x_i - x_s) pitch acc + y_i roll acc */
        double az = a->wdot - p->xsc[i] * a->qdot + p->yc[i] * a->pdot;
        c->st.r[vr_ba[i]] = SENSE(az, body_accel_sensor);
    }
    R(wheel_accel_fl) = SENSE(a->zudd[0], wheel_accel_sensor);
    R(wheel_accel_fr) = SENSE(a->zudd[1], wheel_accel_sensor);
    for (i = 0; i < 4; i++) c->st.r[vr_stroke[i]] = SENSE(a->stroke[i], stroke_sensor);
}

/* Evaluate the model at the current state (time t, step inputs u) and write
 * every output; h is the communication step just taken (0 at start). */
static void update_outputs(VsInstance *c, const PlantInputs *u, double t, double h)
{
    PlantAux aux;
    double dx[PX_N];
    plant_eval(&c->res.p, u, t, M.x, dx, &aux);
    ground_truth(c, &aux);
    sensors(c, &aux, h);
}

/* ---- initial state --------------------------------------------------------- */

/* Static equilibrium on the road heights given at start: wheels on the road
 * with their static tyre deflection, the body on the plane through the
 * axle means (a warped road leaves a small transient).  On a banked road the
 * tyres start deflected sideways so that they hold the car against the
 * lateral gravity m g sin(bank), shared by the axles as the static loads
 * are (no yaw moment); the load transfer and the body roll then settle. */
static void initial_state(VsInstance *c)
{
    const PlantParams *p = &c->res.p;
    const int vr_road[4] = CORNER_VRS(road_height), vr_cur[4] = CORNER_VRS(damper_current);
    double road[4], front, rear, pitch;
    int i;
    memset(&M, 0, sizeof M);
    for (i = 0; i < 4; i++) road[i] = c->st.r[vr_road[i]];
    front = 0.5 * (road[0] + road[1]);
    rear = 0.5 * (road[2] + road[3]);
    pitch = -(front - rear) / R(wheelbase);                  /* front up = nose up = negative */
    M.x[X_THETA] = pitch;
    M.x[X_Z] = front + p->xsc[0] * pitch;
    M.x[X_PHI] = 0.5 * ((road[0] - road[1]) / R(track_front) + (road[2] - road[3]) / R(track_rear));
    M.x[X_VX] = R(vx_start);
    for (i = 0; i < 4; i++) {
        const int front = i < 2;
        double share = 0.5 * p->m * (front ? 1.0 - R(cog_to_front_axle) / R(wheelbase)
                                           : R(cog_to_front_axle) / R(wheelbase));
        M.x[X_UY + i] = p->sigma_y * share * p->g * sin(R(road_bank_angle)) /
                        tyre_cornering_stiffness(&p->tyre[front ? 0 : 1], p->fz0[i]);
        M.x[X_OMEGA + i] = R(vx_start) / p->rad[i];
        M.x[X_ZU + i] = road[i];
        M.x[X_ID + i] = vs_clamp(c->st.r[vr_cur[i]], p->damper.current_min, p->damper.current_max);
        M.road_prev[i] = road[i];
        M.ws_filt[i] = M.x[X_OMEGA + i];
    }
    vs_rng_seed(&M.rng, (uint64_t)(int64_t)I(seed));
}

/* ---- the callbacks ------------------------------------------------------------ */

fmi2Status model_initialize(VsInstance *c)
{
    PlantInputs u;
    fmi2Status s;
    memset(&c->res, 0, sizeof c->res);
    if ((s = check_rules(c)) != fmi2OK) return s;
    if ((s = derive(c, &c->res.p)) != fmi2OK) return s;
    single_track_figures(c, &c->res.p);
    initial_state(c);
    read_inputs(c, &u, c->st.time, 0.0);
    update_outputs(c, &u, c->st.time, 0.0);
    return fmi2OK;
}

fmi2Status model_do_step(VsInstance *c, fmi2Real h)
{
    static const int vr_road[4] = CORNER_VRS(road_height);
    PlantInputs u;
    PlantCtx ctx;
    int j, k, steps;
    double hs;
    if (!(h / R(internal_step) < (double)VS_MAX_SUBSTEPS))
        return vs_error(c, "communication step %g s is more than %d internal steps of %g s", h,
                        VS_MAX_SUBSTEPS, R(internal_step));
    read_inputs(c, &u, c->st.time, h);
    ctx.p = &c->res.p;
    ctx.u = &u;
    steps = vs_substeps(h, R(internal_step));
    hs = h / steps;
    for (k = 0; k < steps; k++) {    /* RK4, and the brakes' stick-slip between its steps */
        double before[4];
        for (j = 0; j < 4; j++) before[j] = M.x[X_OMEGA + j];
        plant_brake_directions(&u, M.x);
        vs_rk4_step(plant_deriv, &ctx, c->st.time + k * hs, hs, M.x, PX_N);
        plant_step_events(&c->res.p, &u, c->st.time + (k + 1) * hs, M.x, before);
    }
    for (j = 0; j < 4; j++) M.held[j] = u.held[j];
    for (j = 0; j < PX_N; j++)
        if (!isfinite(M.x[j]))
            return vs_error(c, "the vehicle state diverged (state %d) in the step from t = %g", j, c->st.time);
    /* the body model is linear in roll and pitch: past BODY_ANGLE_LIMIT the car is rolling
     * (or pitching) over and the results would be meaningless */
    if (fabs(M.x[X_PHI]) > BODY_ANGLE_LIMIT || fabs(M.x[X_THETA]) > BODY_ANGLE_LIMIT)
        return vs_error(c, "the vehicle is rolling over at t = %g (roll = %g rad, pitch = %g rad): "
                        "the small-angle body model is not valid beyond %g rad", c->st.time + h,
                        M.x[X_PHI], M.x[X_THETA], BODY_ANGLE_LIMIT);
    update_outputs(c, &u, c->st.time + h, h);
    for (j = 0; j < 4; j++) M.road_prev[j] = c->st.r[vr_road[j]];
    return fmi2OK;
}

void model_release(VsInstance *c)
{
    (void)c;   /* nothing allocated */
}

#if defined(__GNUC__)
#pragma GCC visibility pop
#endif
