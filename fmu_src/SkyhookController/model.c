/* SkyhookController: semi-active modal skyhook.
 *
 * Modal velocities: in modes 0 and 1 from the five accelerometers, the body
 * accelerations above three wheels fitted by a rigid plane (a_i = z'' - x_i
 * theta'' + y_i phi'', corner i at x_i forward, y_i left of the body centre
 * of gravity; roll positive left side up, pitch positive nose down) and
 * integrated by leaky integrators v' = a - v / integrator_time_constant (a
 * high-pass against drift); in mode 2 the external inputs *_in, with
 * external_highpass through the same leaky integrators fed with their
 * difference quotient over the step (the band of the accelerometer estimate,
 * started at rest on the inputs of the first step).
 *
 * Stroke velocities: the backward difference of each stroke over the step,
 * low-passed (time constant stroke_derivative_time_constant), or with
 * stroke_tracker_acceleration > 0 an alpha-beta tracker per stroke (the
 * steady-state Kalman filter of a stroke whose acceleration is white noise of
 * that standard deviation over a step, read with noise stroke_tracker_noise);
 * in mode 1 the front ones are joined to
 * the wheel and body accelerometers by a complementary filter,
 * v' = (a_wheel - a_body) + (v_derivative - v) / complementary_time_constant.
 *
 * Impact detection (impact_crest_factor > 0): per corner the mean square of the stroke velocity
 * through a lag of impact_rms_time_constant (normalised by the lag's weight of the samples seen, so
 * that it holds from the first step on); a stroke speed beyond impact_crest_factor times the
 * RMS before this sample and beyond impact_velocity_min is an impact, and for impact_hold_time
 * after the last one the skyhook gains c_heave, c_roll, c_pitch are multiplied by impact_gain_heave,
 * impact_gain_roll, impact_gain_pitch (impact_active).  A
 * rough road's texture rarely reaches such a crest; an isolated pothole or bump does.
 *
 * Modal skyhook (modes 1, 2): [F_heave, M_roll, M_pitch] = -[c_heave w,
 * c_roll p, c_pitch q] on the modal velocities (low-passed with
 * velocity_filter_time_constant), plus the acceleration-driven
 * damping (ADD) term -[add_heave, add_roll, add_pitch] on the modal
 * accelerations (the derivative of the modal velocities used, low-passed with
 * acceleration_filter_time_constant).  With sh_add_crossover f_c > 0 the two
 * are mixed as in Savaresi's SH-ADD: per mode the skyhook term alone where
 * |velocity| >= |acceleration| / (2 pi f_c) (motion below f_c), else the ADD
 * term alone; with f_c = 0 their sum.  The modal forces are allocated to the
 * corner forces F_i (upward on the body) by the pseudo-inverse of the geometry
 * (F_heave = sum F_i, M_roll = sum y_i F_i, M_pitch = -sum x_i F_i), and a
 * groundhook term F_i += groundhook (w - x_i q + y_i p + v_i) (the unsprung
 * mass's velocity: body corner velocity plus stroke velocity) is added.  The
 * damper current reaches the plant late (one communication step and the
 * valve's lag): the stroke velocity the force is clipped and inverted at is
 * predicted stroke_velocity_lead ahead, v + lead dv/dt.  A damper
 * pushes the body up while compressed (stroke velocity v > 0) and down in
 * rebound: F_i is clipped to the band the damper gives at v (sign of v,
 * between the soft and the hard curve; a force of the wrong sign gets the soft
 * curve), then the inverse damper map (vs_damper_current, the plant's map)
 * gives the current.  Mode 0: passive_current on every damper.  The command is
 * limited to [current_limit_min, current_limit_max] within the map's range,
 * and rate limited by current_rate_max.
 *
 * Outputs at a communication point come from the inputs held over the step
 * just taken. */
#include <math.h>
#include "vs_fmu.h"
#include "vs_numerics.h"

#define TWO_PI 6.283185307179586

static fmi2Status setup_map(VsInstance *c)
{
    static const int vr[VS_GROUP_DAMPER_MAP_N] = VS_GROUP_DAMPER_MAP;
    const char *rule = "";
    int bad = vs_damper_load(&M.map, c->st.r, vr, &rule);
    if (bad >= 0)
        return vs_error(c, "parameter %s = %g is invalid in the damper map %s", vs_real_vars.name[vr[bad]],
                        c->st.r[vr[bad]], rule);
    return fmi2OK;
}

/* Corner positions (from the body centre of gravity) in the order fl, fr, rl, rr. */
static void corners(const VsInstance *c, double x[4], double y[4])
{
    x[0] = x[1] = R(lf);
    x[2] = x[3] = -R(lr);
    y[0] = 0.5 * R(track_front);
    y[1] = -0.5 * R(track_front);
    y[2] = 0.5 * R(track_rear);
    y[3] = -0.5 * R(track_rear);
}

/* alloc = G^T (G G^T)^-1 with G = [1 1 1 1; y; -x]. */
static void setup_allocation(VsInstance *c)
{
    double x[4], y[4], g[3][4], a[3][3], inv[3][3], det;
    int i, j, k;
    corners(c, x, y);
    for (k = 0; k < 4; k++) {
        g[0][k] = 1.0;
        g[1][k] = y[k];
        g[2][k] = -x[k];
    }
    for (i = 0; i < 3; i++)
        for (j = 0; j < 3; j++) {
            a[i][j] = 0.0;
            for (k = 0; k < 4; k++) a[i][j] += g[i][k] * g[j][k];
        }
    inv[0][0] = a[1][1] * a[2][2] - a[1][2] * a[2][1];
    inv[0][1] = a[0][2] * a[2][1] - a[0][1] * a[2][2];
    inv[0][2] = a[0][1] * a[1][2] - a[0][2] * a[1][1];
    inv[1][0] = a[1][2] * a[2][0] - a[1][0] * a[2][2];
    inv[1][1] = a[0][0] * a[2][2] - a[0][2] * a[2][0];
    inv[1][2] = a[0][2] * a[1][0] - a[0][0] * a[1][2];
    inv[2][0] = a[1][0] * a[2][1] - a[1][1] * a[2][0];
    inv[2][1] = a[0][1] * a[2][0] - a[0][0] * a[2][1];
    inv[2][2] = a[0][0] * a[1][1] - a[0][1] * a[1][0];
    det = a[0][0] * inv[0][0] + a[0][1] * inv[1][0] + a[0][2] * inv[2][0];
    for (k = 0; k < 4; k++)
        for (j = 0; j < 3; j++) {
            double s = 0.0;
            for (i = 0; i < 3; i++) s += g[i][k] * inv[i][j];
            M.alloc[k][j] = s / det;
        }
}

static fmi2Status check_parameters(VsInstance *c)
{
    /* single-parameter ranges are min/max in SkyhookController.xml, checked by the layer */
    M.current_lo = fmax(R(current_limit_min), R(damper_current_min));
    M.current_hi = fmin(R(current_limit_max), R(damper_current_max));
    if (!(M.current_lo <= M.current_hi))
        return vs_error(c, "parameters current_limit_min = %g and current_limit_max = %g leave no "
                        "current within the damper map's [%g, %g] A", R(current_limit_min),
                        R(current_limit_max), R(damper_current_min), R(damper_current_max));
    return fmi2OK;
}

static double finite_or_zero(double v)
{
    return isfinite(v) ? v : 0.0;
}

/* The force closest to f that a semi-active damper gives at stroke velocity v. */
static double clip_to_band(const VsDamperMap *map, double f, double v)
{
    double fs, fh;
    if (v == 0.0) return 0.0;
    vs_damper_band(map, v, &fs, &fh);
    return v > 0.0 ? vs_clamp(f, fs, fh) : vs_clamp(f, fh, fs);
}

/* The modal demand [F_heave, M_roll, M_pitch] from the modal velocities used: the skyhook
 * and ADD terms, summed or mixed (see the header); advances the modal accelerations. */
static void modal_demand(VsInstance *c, double h, const double vel[3], double modal[3])
{
    const int impact = B(impact_active);      /* set by detect_impacts() earlier in this step */
    const double gain_sh[3] = {R(c_heave) * (impact ? R(impact_gain_heave) : 1.0),
                               R(c_roll) * (impact ? R(impact_gain_roll) : 1.0),
                               R(c_pitch) * (impact ? R(impact_gain_pitch) : 1.0)};
    const double gain_add[3] = {R(add_heave), R(add_roll), R(add_pitch)};
    const double fc = R(sh_add_crossover), ta = R(acceleration_filter_time_constant);
    const double tv = R(velocity_filter_time_constant);
    int j;
    for (j = 0; j < 3; j++) {
        double sh, add;
        if (h > 0.0)
            M.modal_acc[j] = vs_lag(M.modal_acc[j], (vel[j] - M.vel_prev[j]) / h, ta, h);
        else
            M.modal_acc[j] = 0.0;
        M.vel_prev[j] = vel[j];
        M.vel_filtered[j] = h > 0.0 ? vs_lag(M.vel_filtered[j], vel[j], tv, h) : vel[j];
        sh = -gain_sh[j] * M.vel_filtered[j];
        add = -gain_add[j] * M.modal_acc[j];
        if (fc > 0.0)
            modal[j] = TWO_PI * fc * fabs(M.vel_filtered[j]) >= fabs(M.modal_acc[j]) ? sh : add;
        else
            modal[j] = sh + add;
    }
}

/* The stroke velocity the current is set for: predicted lead [s] ahead from its change over
 * the step, its magnitude raised to the envelope of the recent ones (a peak hold decaying with
 * stroke_velocity_envelope_time_constant), so that the current does not give more than the
 * demanded force if the stroke speeds up again before the current has changed. */
static double lead_velocity(VsInstance *c, int k, double v, double h)
{
    const double te = R(stroke_velocity_envelope_time_constant);
    double dv = h > 0.0 ? (v - M.stroke_vel_prev[k]) / h : 0.0, vp;
    M.stroke_vel_prev[k] = v;
    vp = v + R(stroke_velocity_lead) * dv;
    if (!(te > 0.0)) return vp;
    M.stroke_envelope[k] = fmax(fabs(vp), h > 0.0 ? M.stroke_envelope[k] * exp(-h / te) : 0.0);
    return vp > 0.0 ? M.stroke_envelope[k] : (vp < 0.0 ? -M.stroke_envelope[k] : 0.0);
}

/* Advance the estimators over h (h = 0: initialise them) and compute the outputs. */
/* Stage 1: the five-accelerometer estimate of the modal velocities (planar fit of the three body
 * accelerometers, then leaky integration), kept in the state; a[] are the body accelerations. */
static void accelerometer_estimate(VsInstance *c, double h, const double a[3], const double x[4],
                                   const double y[4])
{
    const double tau = R(integrator_time_constant);
    double a_front, a_rear, roll_acc, pitch_acc, heave_acc;
    roll_acc = (a[0] - a[1]) / (y[0] - y[1]);
    a_front = 0.5 * (a[0] + a[1]) - 0.5 * (y[0] + y[1]) * roll_acc;  /* at y = 0, x = lf */
    a_rear = a[2] - y[2] * roll_acc;                                   /* at y = 0, x = -lr */
    pitch_acc = (a_rear - a_front) / (x[0] - x[2]);
    heave_acc = a_front + x[0] * pitch_acc;
    M.heave_vel = vs_lag(M.heave_vel, heave_acc * tau, tau, h);
    M.roll_rate = vs_lag(M.roll_rate, roll_acc * tau, tau, h);
    M.pitch_rate = vs_lag(M.pitch_rate, pitch_acc * tau, tau, h);
}

/* Steady-state gains of the alpha-beta tracker (the Kalman filter of a white-noise acceleration
 * model sampled each step) for the tracking index lambda = sigma_a h^2 / sigma_noise (Kalata). */
static void tracker_gains(double lambda, double *alpha, double *beta)
{
    /* r = (4 + lambda - sqrt(lambda^2 + 8 lambda)) / 4, written without the cancellation (and
     * without overflow: lambda = inf gives r = 0, the dead-beat tracker) */
    const double r = 4.0 / (4.0 + lambda + sqrt(lambda) * sqrt(lambda + 8.0));
    *alpha = 1.0 - r * r;
    *beta = 2.0 * (1.0 - r) * (1.0 - r);
}

/* Stage 2: the stroke velocities v[] (backward difference, low-passed, or the alpha-beta tracker;
 * at the front, in mode 1, blended with the wheel-minus-body accelerations by a complementary
 * filter). */
static void stroke_velocities(VsInstance *c, double h, const double a[3], double v[4])
{
    const double td = R(stroke_derivative_time_constant), tc = R(complementary_time_constant);
    double stroke[4];
    int k;
    stroke[0] = finite_or_zero(R(stroke_fl));
    stroke[1] = finite_or_zero(R(stroke_fr));
    stroke[2] = finite_or_zero(R(stroke_rl));
    stroke[3] = finite_or_zero(R(stroke_rr));
    double alpha = 0.0, beta = 0.0;
    if (h > 0.0 && R(stroke_tracker_acceleration) > 0.0)
        tracker_gains(R(stroke_tracker_acceleration) * h * h / R(stroke_tracker_noise), &alpha, &beta);
    for (k = 0; k < 4; k++) {
        if (!(h > 0.0)) {
            M.stroke_vel[k] = 0.0;
            M.stroke_est[k] = stroke[k];
        } else if (alpha > 0.0) {   /* alpha-beta tracker */
            const double predicted = M.stroke_est[k] + h * M.stroke_vel[k], e = stroke[k] - predicted;
            M.stroke_est[k] = predicted + alpha * e;
            M.stroke_vel[k] += beta / h * e;
        } else {   /* backward difference over the step, then a first-order low-pass */
            M.stroke_vel[k] = vs_lag(M.stroke_vel[k], (stroke[k] - M.stroke_prev[k]) / h, td, h);
            M.stroke_est[k] = stroke[k];
        }
        M.stroke_prev[k] = stroke[k];
        v[k] = M.stroke_vel[k];
    }
    if (I(mode) == SKYHOOK_MODE_ACCELEROMETERS) {
        double rel[2];
        rel[0] = finite_or_zero(R(wheel_accel_fl)) - a[0];
        rel[1] = finite_or_zero(R(wheel_accel_fr)) - a[1];
        for (k = 0; k < 2; k++) {
            M.stroke_vel_front[k] = vs_lag(M.stroke_vel_front[k], v[k] + tc * rel[k], tc, h);
            v[k] = M.stroke_vel_front[k];
        }
    }
}

#define IMPACT_SQUARE_MAX 100.0 /* (m/s)^2: a stroke speed of 10 m/s, beyond any damper's stroke */

/* Stage 2b: impact detection on the stroke velocities v[] (see the header): counts down the hold,
 * restarts it at an impact, then advances each corner's mean square. */
static void detect_impacts(VsInstance *c, double h, const double v[4])
{
    const double crest = R(impact_crest_factor), a = h > 0.0 ? exp(-h / R(impact_rms_time_constant)) : 0.0;
    int k, impact = 0;
    for (k = 0; k < 4; k++) {
        /* the lag's mean over the samples seen so far (divided by its weight: no warm-up with a
         * mean square still near its zero start); a square capped at IMPACT_SQUARE_MAX, so that one
         * absurd stroke sample cannot hold the mean square at infinity */
        const double speed = fabs(v[k]), square = fmin(v[k] * v[k], IMPACT_SQUARE_MAX);
        if (crest > 0.0 && M.impact_weight > 0.0 && speed > R(impact_velocity_min)
            && speed > crest * sqrt(M.stroke_mean_square[k] / M.impact_weight))
            impact = 1;
        if (h > 0.0) M.stroke_mean_square[k] = a * M.stroke_mean_square[k] + (1.0 - a) * square;
    }
    if (h > 0.0) M.impact_weight = a * M.impact_weight + (1.0 - a);
    M.impact_hold = impact ? R(impact_hold_time) : fmax(M.impact_hold - h, 0.0);
    B(impact_active) = M.impact_hold > 0.5 * h ? fmi2True : fmi2False;
}

/* Stage 3: the modal velocities the controller uses: external (mode 2; with external_highpass in the
 * band of the estimate) or the estimate. */
static void modal_velocities(VsInstance *c, double h, double vel[3])
{
    if (I(mode) == SKYHOOK_MODE_EXTERNAL) {
        vel[0] = finite_or_zero(R(heave_velocity_in));
        vel[1] = finite_or_zero(R(roll_rate_in));
        vel[2] = finite_or_zero(R(pitch_rate_in));
        if (B(external_highpass)) {
            /* at rest on the inputs of the first step taken (a coupled input may hold its start
             * value until then): an offset of the source never shows */
            const double tau = R(integrator_time_constant);
            const int start = !(h > 0.0) || !M.external_started;
            int k;
            for (k = 0; k < 3; k++) {
                M.external_band[k] = start ? 0.0
                    : vs_lag(M.external_band[k], (vel[k] - M.external_prev[k]) / h * tau, tau, h);
                M.external_prev[k] = vel[k];
                vel[k] = M.external_band[k];
            }
            M.external_started = h > 0.0;
        }
    } else {
        vel[0] = M.heave_vel;
        vel[1] = M.roll_rate;
        vel[2] = M.pitch_rate;
    }
    R(heave_velocity_used) = vel[0];
    R(roll_rate_used) = vel[1];
    R(pitch_rate_used) = vel[2];
}

/* Stage 4: corner forces (modal demand allocated, groundhook, clipped to the damper's band at the
 * lead stroke velocity) and the currents that give them, rate-limited; target[] the forces. */
static void corner_currents(VsInstance *c, double h, const double vel[3], const double v[4],
                            const double x[4], const double y[4], double target[4])
{
    const ModelState *r = &M;
    double modal[3];
    int k, j;
    modal_demand(c, h, vel, modal);
    for (k = 0; k < 4; k++) {
        double f = 0.0, i_cmd, vp = lead_velocity(c, k, v[k], h);
        if (I(mode) == SKYHOOK_MODE_PASSIVE) {
            i_cmd = vs_clamp(R(passive_current), r->current_lo, r->current_hi);
            target[k] = vs_damper_force(&r->map, i_cmd, v[k]);
        } else {
            for (j = 0; j < 3; j++) f += r->alloc[k][j] * modal[j];
            f += R(groundhook) * (vel[0] - x[k] * vel[2] + y[k] * vel[1] + v[k]);
            target[k] = clip_to_band(&r->map, f, vp);
            i_cmd = vs_clamp(vs_damper_current(&r->map, target[k], vp), r->current_lo,
                             r->current_hi);
        }
        if (h > 0.0 && R(current_rate_max) > 0.0)
            i_cmd = vs_clamp(i_cmd, M.current[k] - R(current_rate_max) * h,
                             M.current[k] + R(current_rate_max) * h);
        M.current[k] = i_cmd;
    }
}

/* Stage 5: the outputs of this step. */
static void write_outputs(VsInstance *c, const double v[4], const double target[4])
{
    R(damper_current_fl) = M.current[0];
    R(damper_current_fr) = M.current[1];
    R(damper_current_rl) = M.current[2];
    R(damper_current_rr) = M.current[3];
    R(stroke_velocity_fl) = v[0];
    R(stroke_velocity_fr) = v[1];
    R(stroke_velocity_rl) = v[2];
    R(stroke_velocity_rr) = v[3];
    R(force_target_fl) = target[0];
    R(force_target_fr) = target[1];
    R(force_target_rl) = target[2];
    R(force_target_rr) = target[3];
}

static void update(VsInstance *c, double h)
{
    double a[3], v[4], vel[3], target[4], x[4], y[4];
    a[0] = finite_or_zero(R(body_accel_fl));
    a[1] = finite_or_zero(R(body_accel_fr));
    a[2] = finite_or_zero(R(body_accel_rl));
    corners(c, x, y);
    accelerometer_estimate(c, h, a, x, y);
    stroke_velocities(c, h, a, v);
    detect_impacts(c, h, v);
    modal_velocities(c, h, vel);
    corner_currents(c, h, vel, v, x, y, target);
    write_outputs(c, v, target);
}

fmi2Status model_initialize(VsInstance *c)
{
    fmi2Status s = check_parameters(c);
    int k;
    if (s != fmi2OK) return s;
    s = setup_map(c);
    if (s != fmi2OK) return s;
    setup_allocation(c);
    M.heave_vel = M.roll_rate = M.pitch_rate = 0.0;
    M.stroke_vel_front[0] = M.stroke_vel_front[1] = 0.0;
    for (k = 0; k < 4; k++) M.current[k] = M.stroke_vel_prev[k] = M.stroke_envelope[k] = 0.0;
    for (k = 0; k < 3; k++) M.vel_prev[k] = M.modal_acc[k] = M.vel_filtered[k] = 0.0;
    for (k = 0; k < 4; k++) M.stroke_mean_square[k] = 0.0;
    M.impact_hold = M.impact_weight = 0.0;
    update(c, 0.0);
    return fmi2OK;
}

fmi2Status model_do_step(VsInstance *c, fmi2Real h)
{
    update(c, h);
    return fmi2OK;
}

void model_release(VsInstance *c)
{
    (void)c;
}
