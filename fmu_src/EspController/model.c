/* EspController: yaw stability control with a monitored yaw-rate sensor.
 *
 * Vehicle speed v from the rear (non-driven) wheel speeds times the rolling
 * radius: their mean, or the maximum of all four while braking (brake_demand
 * above braking_threshold or stability braking), so that one locking wheel
 * does not pull the estimate down (of the rear two while a drive torque is
 * requested: a driven wheel may spin).
 *
 * Reference yaw rate r_ref = v delta / (L + K_us v^2), delta = steering-wheel
 * angle / steering_ratio, limited to +-mu_estimate g / v, then lagged by
 * reference_time_constant (the car's yaw response is not instantaneous: a
 * static reference would call every brisk steering input understeer).
 *
 * Yaw-moment control on e = r_ref - r (r = yaw_rate_used): active above
 * min_speed once |e| > activation_threshold, inactive again when |e| <
 * deactivation_threshold; while active M_z = yaw_kp e_db + yaw_ki integral(e_db),
 * e_db = sign(e) max(|e| - dead_band, 0), limited to +-yaw_moment_max (the
 * integral does not wind up while limited, and is reset on deactivation).
 * M_z > 0 (to the left) brakes a left wheel, M_z < 0 a right one; the front
 * wheel when the car oversteers (e r < 0: it yaws more than the reference, or
 * against it), the rear one when it understeers.  Brake force 2 |M_z| / track,
 * torque = force * rolling_radius, added to the driver's demand split by
 * brake_balance, each wheel limited to brake_torque_max; while the driver brakes, the moment
 * is first taken by releasing the wheels of the other side.  On an estimated yaw rate
 * (yaw_rate_source virtual, or after limp-home) r is, while the controller brakes a wheel of one
 * axle and the other axle's wheels roll freely, that axle's kinematic yaw rate
 * (braked_axle_kinematic; see braked_axle_kinematic()).
 *
 * Sensor monitor, conditions on yaw_rate_sensor (fault_code bits):
 *   1 not finite, or |r| >= sensor_range;
 *   2 stuck: within stuck_tolerance of one value while the reference signal
 *     moved over more than stuck_excitation;
 *   4 residual: |r - reference| (lagged) > residual_threshold +
 *     residual_threshold_ay |ay|;
 *   8 qualifier: yaw_rate_sensor_valid false (the sensor, or the bus, says the
 *     value is lost or implausible): sensor_fault rises at this sample, without
 *     debouncing, and the value is not used (the last valid one is kept);
 *  16 noise: the sensor's sample-to-sample steps beyond a physical yaw
 *     acceleration, averaged, exceed noise_threshold;
 *  32 jump: a single step of the sensor beyond a physical yaw acceleration
 *     that the references it can be checked against do not follow (see
 *     jump_check(): a fault that starts while the kinematic reference is not
 *     trusted is found at once);
 *  64 gain: in quasi-steady cornering the sensor reads less than
 *     gain_ratio_min times ay / v and the virtual sensor, which agree (see
 *     gain_check()), or while the stability control brakes a rear wheel less
 *     than that times the front wheels' kinematic yaw rate and the virtual
 *     sensor, which agree (see gain_transient_check());
 * (2, 4, 32 and 64 above monitor_min_speed only; an ay_sensor frozen for
 * ay_stuck_time counts as failed, see ay_frozen()).  The reference is chosen by
 * monitor_reference: the virtual sensor, trusted only once its valid input
 * (yaw_rate_virtual_valid) has been true for virtual_valid_hold_time; the
 * rear-wheel kinematic yaw rate corrected for load transfer, trusted only while
 * the rear wheels roll freely, |ay| is within kinematic_ay_max and (alone) the
 * road is not rough; the lateral acceleration ay_reference_factor ay / v; or
 * the last two, a residual only when the sensor disagrees with each (see
 * monitor()).  Any condition counts an
 * up/down counter up, none counts it down; sensor_fault rises when it reaches
 * debounce_time and falls when it is back at 0.  With yaw_rate_source 2, the
 * first sensor_fault latches limp_home and the controller uses
 * yaw_rate_virtual from then on, until monitor_reset (or fmi2Reset).
 *
 * NaN: the FMI layer refuses non-finite values in fmi2SetReal (fmi2Error), so
 * a lost value arrives as a substitute with its qualifier false (see the
 * FaultInjector); the monitor nevertheless treats a non-finite reading as out
 * of range and the controller keeps the last finite value, so nothing NaN
 * reaches the outputs.
 *
 * Traction control (front-wheel drive): drive slip of each front wheel
 * (w R - v) / max(v, 1 m/s); drive_torque = drive_torque_request less a
 * one-sided PI on the smaller slip beyond asr_slip_target, and a front wheel
 * slipping beyond asr_brake_slip and by asr_brake_slip_difference more than the
 * other is braked by a one-sided PI (split friction: the spinning wheel is held
 * so that the other one drives).
 *
 * Anti-lock braking (above abs_min_speed): slip thresholds per wheel against a
 * reference speed (vehicle_speed, rate-limited while the driver brakes); on
 * split friction (one front wheel released first while braking straight) the
 * yaw-moment build-up delay on the other front wheel and rear select-low, and on
 * an estimated yaw rate the controller's split-friction measures (see
 * yaw_moment_delay(), anti_lock(), select_yaw_rate()).
 *
 * Outputs at a communication point come from the inputs held over the step
 * just taken. */
#include <math.h>
#include "vs_fmu.h"
#include "vs_numerics.h"

#define GRAVITY 9.80665

static double finite_or(double v, double fallback)
{
    return isfinite(v) ? v : fallback;
}

/* The ranges and the enumerations of the parameters are declared in the model
 * description and checked by the generated vs_check_parameters; here only the
 * relations between parameters. */
/* Whether the driver brakes: brake_demand beyond braking_threshold. */
static int driver_brakes(const VsInstance *c)
{
    return finite_or(R(brake_demand), 0.0) > R(braking_threshold);
}

/* Whether ay_sensor counts as failed: it has not changed at all for ay_stuck_time (M.ay_frozen_time,
 * kept by ay_frozen(); 0: no such check). */
static int ay_failed(const VsInstance *c)
{
    return R(ay_stuck_time) > 0.0 && M.ay_frozen_time >= R(ay_stuck_time) - 1e-9;
}

/* Braking straight as the anti-lock braking sees it: |ay| within abs_straight_ay_max (not the
 * unloaded inner wheel of a turn), ay the lateral acceleration sensor or, while the monitor finds it
 * failed (not changing for ay_stuck_time), v times the yaw rate the controller uses: a failed ay
 * that reads 0 would make every turn look straight.  Within the first ay_stuck_time of a failure
 * the stuck reading still decides, and a split friction found then stays found until the driver
 * releases the brake. */
static int braking_straight(const VsInstance *c)
{
    const double ay = ay_failed(c) ? R(vehicle_speed) * finite_or(R(yaw_rate_used), 0.0) : finite_or(R(ay_sensor), 0.0);
    return fabs(ay) <= R(abs_straight_ay_max);
}

static fmi2Status check_parameters(VsInstance *c)
{
    if (R(deactivation_threshold) > R(activation_threshold))
        return vs_error(c, "parameter deactivation_threshold = %g must not exceed "
                        "activation_threshold = %g", R(deactivation_threshold),
                        R(activation_threshold));
    if (!(R(abs_slip_apply) < R(abs_slip_release)))
        return vs_error(c, "parameter abs_slip_apply = %g must lie in [0, abs_slip_release = %g)",
                        R(abs_slip_apply), R(abs_slip_release));
    return fmi2OK;
}

/* Whether the controller uses the virtual sensor's estimate (yaw_rate_source virtual, or limp_home). */
static int estimated_yaw_rate(const VsInstance *c)
{
    return I(yaw_rate_source) == YAW_RATE_SOURCE_VIRTUAL || M.latched;
}

/* Whether the measures on an estimated yaw rate under braking on split friction apply
 * (split_friction_virtual: see select_yaw_rate() and yaw_moment()). */
static int split_friction_measures(const VsInstance *c)
{
    return M.split_friction && estimated_yaw_rate(c) && B(split_friction_virtual);
}

/* Stage 7b, the yaw-moment build-up delay (GMA) over the step h: at the first anti-lock release of
 * a front wheel since the driver began to brake, while the other front wheel rolls and the car
 * brakes straight (braking_straight(): split friction, not the unloaded inner wheel of a turn: the released
 * wheel is on the low-friction side), the other wheel's share of the
 * driver's demand is limited (in allocate_brakes) to the torque the released wheel carried when it
 * began to slip, rising from there at abs_gma_rate: the yaw moment of the unequal brake forces
 * builds up slowly enough for the driver to counter-steer and for the stability control to act.
 * It ends when the limit reaches the driver's share, when that wheel is released too (the
 * friction is not split), when the driver stops braking or below abs_min_speed.  rising[k]: front
 * wheel k began a release phase at this update, lock[k] the torque it carried then. */
static void yaw_moment_delay(VsInstance *c, double h, double v, const int rising[2], const double lock[2],
                             const double tq[2])
{
    const double demand = finite_or(R(brake_demand), 0.0);
    const double share = 0.5 * R(brake_balance) * fmax(demand, 0.0);
    int k;
    if (!driver_brakes(c)) M.abs_cycled[0] = M.abs_cycled[1] = M.split_friction = 0;
    if (M.split_friction) M.split_age += h;
    if (!B(abs_enabled) || !driver_brakes(c) || v <= R(abs_min_speed)) {
        M.gma_wheel = -1;
    } else if (M.gma_wheel >= 0) {
        M.gma_limit += R(abs_gma_rate) * h;
        if (rising[M.gma_wheel]) {
            M.gma_wheel = -1;
            if (M.split_age <= R(abs_split_confirm_time)) {   /* released as soon: not split after all */
                M.split_friction = 0;
                M.split_side = 0;
            }
        } else if (M.gma_limit >= share) {
            M.gma_wheel = -1;
        }
    } else if (braking_straight(c)) {
        for (k = 0; k < 2; k++)
            if (rising[k] && !rising[1 - k] && !M.abs_cycled[k] && !M.abs_cycled[1 - k]) {
                M.split_friction = 1;
                M.split_side = k == 1 ? 1 : -1;
                M.split_age = 0.0;
                if (B(abs_gma_enabled)) {
                    M.gma_wheel = 1 - k;
                    M.gma_limit = fmin(tq[1 - k], lock[k]);
                }
            }
    }
    for (k = 0; k < 2; k++)
        if (rising[k]) M.abs_cycled[k] = 1;
    B(abs_gma_active) = M.gma_wheel >= 0 ? fmi2True : fmi2False;
    B(abs_split_friction) = M.split_friction ? fmi2True : fmi2False;
}

/* Stage 7, anti-lock braking over the step h: each wheel whose slip (v - w R) / v
 * exceeds abs_slip_release has its brake torque let through at a falling
 * share (abs_release_rate per s) until the slip is below abs_slip_apply, when
 * the share rises again (abs_apply_rate per s).  With abs_rear_select_low the
 * rear wheels, while both are braked and the car brakes straight
 * (braking_straight(), or split friction found), are let through at the
 * lower of their two shares (select-low: on split friction the rear brakes do not
 * yaw the car, and neither rear wheel loses its side force; in a turn the inner
 * rear wheel, unloaded, would hold back the outer one).  Applied to tq[] in place, then the
 * yaw-moment build-up delay is updated (stage 7b); returns whether any wheel is
 * in its release phase. */
static int anti_lock(VsInstance *c, double h, double v, const double w[4], double tq[4])
{
    int k, any = 0, rising[4];
    double lock[4], share[4], vr;
    /* the reference speed: vehicle_speed, rate-limited while the driver brakes */
    if (h > 0.0 && driver_brakes(c))
        M.abs_reference_speed = vs_clamp(v, M.abs_reference_speed - R(abs_reference_deceleration_max) * h,
                                         M.abs_reference_speed + R(abs_reference_acceleration_max) * h);
    else
        M.abs_reference_speed = v;
    vr = M.abs_reference_speed;
    R(abs_reference_speed) = vr;
    for (k = 0; k < 4; k++) {
        double slip = vr > R(abs_min_speed) ? (vr - w[k] * R(rolling_radius)) / vr : 0.0;
        const int was = M.abs_active[k];
        lock[k] = tq[k] * M.abs_gain[k];          /* let through at the last update's share */
        if (!B(abs_enabled) || tq[k] <= 0.0) {
            M.abs_gain[k] = 1.0;
            M.abs_active[k] = 0;
        } else {
            if (slip > R(abs_slip_release)) M.abs_active[k] = 1;
            else if (slip < R(abs_slip_apply)) M.abs_active[k] = 0;
            M.abs_gain[k] = vs_clamp(M.abs_gain[k] + (M.abs_active[k] ? -R(abs_release_rate) : R(abs_apply_rate)) * h,
                                     0.0, 1.0);
        }
        share[k] = M.abs_gain[k];
        rising[k] = M.abs_active[k] && !was;
        any |= M.abs_active[k];
    }
    if (B(abs_enabled) && B(abs_rear_select_low) && tq[2] > 0.0 && tq[3] > 0.0
        && (M.split_friction || braking_straight(c)))
        share[2] = share[3] = fmin(share[2], share[3]);
    yaw_moment_delay(c, h, vr, rising, lock, tq);
    for (k = 0; k < 4; k++) tq[k] *= share[k];
    return any;
}

/* The kinematic yaw rate corrected for the rolling radii under load transfer: a lateral
 * acceleration ay loads the outer rear wheel and unloads the inner one, whose radii then differ by
 * R (c1 ay + c3 ay^3) and make the plain kinematic yaw rate read v (c1 ay + c3 ay^3) / track_rear
 * too much. */
static double kinematic_corrected(VsInstance *c, double v, double r_kin, double ay)
{
    return r_kin - v * ay * (R(kinematic_ay_correction) + R(kinematic_ay_correction_cubic) * ay * ay) / R(track_rear);
}

/* The residual check while the stability control brakes one rear wheel (bias +1 the rear left, -1
 * the rear right, 0 unknown: no check), on the residuals against the kinematic (res_kin) and the
 * lateral-acceleration (res_ay) references.  The braked wheel turns slower, so the kinematic yaw
 * rate errs towards its side (bias res_kin < 0 is explained); its yaw moment turns the car that
 * way ahead of its lateral acceleration, so ay / v lags behind in the same direction (bias res_ay
 * > 0 is explained).  A fault needs both residuals beyond their thresholds on one side, and on
 * that side one of them is not explained by the braking. */
static int one_sided(int bias, double res_kin, double res_ay, double threshold, double threshold_ay)
{
    const double k = bias * res_kin, a = bias * res_ay;
    return (k > threshold && a > threshold_ay) || (k < -threshold && a < -threshold_ay);
}

/* Whether ay_sensor has failed over the step h: it has not changed at all for ay_stuck_time (a
 * healthy accelerometer's noise moves it every few samples; 0: no such check). */
static int ay_frozen(VsInstance *c, double h)
{
    const double ay = finite_or(R(ay_sensor), 0.0);
    M.ay_frozen_time = h > 0.0 && ay == M.ay_previous ? M.ay_frozen_time + h : 0.0;
    M.ay_previous = ay;
    return ay_failed(c);
}

/* The jump check over the step h: a step of the sensor from one sample to the next beyond
 * yaw_acceleration_max h + jump_threshold (beyond any car's yaw acceleration and the sensor's
 * noise) opens a window of jump_window in which the step is confirmed or explained by the
 * references (ref: the virtual, the uncorrected kinematic and the lateral-acceleration yaw rates;
 * trusted: each one's trust now).  A reference is usable for this step if it was trusted when the
 * step came and did not step by as much itself (a common cause: the lateral acceleration failing
 * at the same time); the step is confirmed while, against every usable reference still trusted
 * (at least one), the sensor minus the reference (through the lag residual_filter_time_constant,
 * against the sensor's noise) has moved since just before the step by at least
 * jump_confirm_fraction of the step, in the step's direction.  step: the sensor's change over this
 * sample (0 when it has no previous valid value); the lagged residuals are updated here. */
static int jump_check(VsInstance *c, double h, double step, const double ref[3], const int trusted[3])
{
    const double threshold = R(jump_threshold) + R(yaw_acceleration_max) * h;
    double before[3];
    int k, usable = 0, confirmed = 1;
    for (k = 0; k < 3; k++) {
        before[k] = M.jump_residual[k];
        M.jump_residual[k] = h > 0.0 && M.have_previous_reference
            ? vs_lag(M.jump_residual[k], M.last_sensor - ref[k], R(residual_filter_time_constant), h)
            : M.last_sensor - ref[k];
    }
    if (fabs(step) > threshold && M.have_previous_reference) {
        M.jump_left = R(jump_window);
        M.jump_size = step;
        for (k = 0; k < 3; k++) {
            M.jump_residual_before[k] = before[k];
            M.jump_usable[k] = trusted[k] && !(fabs(ref[k] - M.previous_reference[k]) > threshold
                                               && (ref[k] - M.previous_reference[k]) * step > 0.0);
        }
    } else {
        M.jump_left = fmax(M.jump_left - h, 0.0);
    }
    if (M.jump_left <= 0.0) return 0;
    for (k = 0; k < 3; k++) {
        double moved;
        if (!M.jump_usable[k] || !trusted[k]) continue;
        usable++;
        moved = (M.jump_residual[k] - M.jump_residual_before[k]) * (M.jump_size > 0.0 ? 1.0 : -1.0);
        if (!(moved >= R(jump_confirm_fraction) * fabs(M.jump_size))) confirmed = 0;
    }
    return usable > 0 && confirmed;
}

/* The gain check over the step h: in quasi-steady cornering (ay activity below gain_activity_max)
 * where ay / v (r_ay) and the virtual sensor (trusted: usable) agree within gain_agreement of each
 * other and both exceed gain_reference_min, the sensor reading less than gain_ratio_min times
 * either (all three through the lag gain_filter_time) is a gain fault: a sensor reading a share of
 * the yaw rate errs by little in a transient and makes the stability control brake the inner rear
 * wheel, which takes the kinematic reference away. */
static int gain_check(VsInstance *c, double h, double r_ay, int usable)
{
    const double in[3] = {M.last_sensor, r_ay, M.last_virtual};
    double s, a, w;
    int k;
    for (k = 0; k < 3; k++)
        M.gain_filtered[k] = h > 0.0 ? vs_lag(M.gain_filtered[k], in[k], R(gain_filter_time), h) : in[k];
    s = M.gain_filtered[0];
    a = M.gain_filtered[1];
    w = M.gain_filtered[2];
    if (!usable || !(R(gain_ratio_min) > 0.0) || M.ay_activity >= R(gain_activity_max)) return 0;
    if (!(fabs(a) > R(gain_reference_min) && fabs(w) > R(gain_reference_min) && a * w > 0.0
          && fabs(a - w) < R(gain_agreement) * fabs(a)))
        return 0;
    return fmax(s / a, s / w) < R(gain_ratio_min);
}

/* The transient gain check (fault_code 64 too): while only the stability control brakes a rear wheel
 * (braked 1) and the front wheels have rolled freely for gain_transient_settle_time (M.front_free_time,
 * kept by braked_axle_kinematic(): no driver braking, no brake torque or anti-lock control on them, no
 * traction control, neither slipping under braking, |ay| within kinematic_ay_max) and the drive torque
 * (the last update's) is within gain_transient_drive_torque_max (a driven front wheel slipping below
 * the traction control's threshold, unloaded in a turn or on a rough road, stretches the front
 * kinematic yaw rate; the drive slips themselves cannot tell, they hold the turn's own difference of
 * the wheels' paths), the sensor reads less than gain_ratio_min times both the front wheels' kinematic yaw rate and the
 * virtual sensor (usable: trusted), and by more than residual_threshold less than the smaller of
 * them; the two references must agree within gain_transient_agreement of the virtual one and both
 * exceed gain_reference_min; all three pass the lag gain_transient_filter_time (0: no such check).
 * It needs no ay: in a transient (the sine with dwell) ay / v lags the yaw rate by the sideslip rate,
 * and the rear wheels are the braked ones, but the front wheels' speeds still tell the yaw rate.  The
 * settle time lets the lagged front kinematic yaw rate forget a braked front wheel spinning up again.
 * The filters run at every step; a non-finite front kinematic yaw rate is not fed to them. */
static int gain_transient_check(VsInstance *c, double h, int braked, int usable)
{
    const double kf = R(yaw_rate_kinematic_front);    /* this step's, set first in update() */
    const double in[3] = {M.last_sensor, isfinite(kf) ? kf : M.gain_transient_filtered[1], M.last_virtual};
    const double tau = R(gain_transient_filter_time);
    double s, k, w;
    int i, front_free;
    for (i = 0; i < 3; i++)
        M.gain_transient_filtered[i] = h > 0.0 && tau > 0.0 ? vs_lag(M.gain_transient_filtered[i], in[i], tau, h) : in[i];
    s = M.gain_transient_filtered[0];
    k = M.gain_transient_filtered[1];
    w = M.gain_transient_filtered[2];
    front_free = M.front_free_time >= R(gain_transient_settle_time)
                 && fabs(finite_or(R(drive_torque), 0.0)) <= R(gain_transient_drive_torque_max);
    if (!usable || braked != 1 || !front_free || !(tau > 0.0) || !(R(gain_ratio_min) > 0.0)) return 0;
    if (!(fabs(k) > R(gain_reference_min) && fabs(w) > R(gain_reference_min) && k * w > 0.0
          && fabs(k - w) < R(gain_transient_agreement) * fabs(w)))
        return 0;
    return fmax(s / k, s / w) < R(gain_ratio_min) && fmin(fabs(k), fabs(w)) - fabs(s) > R(residual_threshold);
}

/* Stage 2, the yaw-rate sensor monitor over the step h (h = 0 at initialisation).  braked: 1
 * while only the stability control brakes a rear wheel, 2 while the driver brakes or a rear wheel
 * is under anti-lock control (the rear wheels do not roll freely); with |ay| beyond
 * kinematic_ay_max an inner rear wheel may lift.  The kinematic reference is not trusted in any of
 * these, nor for kinematic_hold_time after; in mode kinematic_and_lateral_acceleration the
 * lateral-acceleration reference then decides (threshold raised with the activity of ay:
 * ay / v - r is the sideslip rate of transients, large at the friction limit), confirmed by the
 * kinematic one on the side of the residual that the braked wheel cannot explain for one of them
 * (see one_sided()), except under braking or beyond kinematic_ay_max (no residual check).  With
 * reference virtual the residual check runs only while the virtual sensor is trusted (valid for
 * virtual_valid_hold_time: its error outlasts an excursion out of its domain). */
static void monitor(VsInstance *c, double h, double v, double r_kin, int braked)
{
    const int ay_failed = ay_frozen(c, h);
    const double raw = R(yaw_rate_sensor), ay = ay_failed ? v * r_kin : finite_or(R(ay_sensor), 0.0);
    const double r_kin_c = kinematic_corrected(c, v, r_kin, ay);
    const double r_ay = R(ay_reference_factor) * ay / (v > 0.1 ? v : 0.1);
    const double tau = R(residual_filter_time_constant);
    const double threshold = R(residual_threshold) + R(residual_threshold_ay) * fabs(ay);
    const int reference = I(monitor_reference);
    const int hard = braked >= 2 || fabs(ay) > R(kinematic_ay_max);
    const double jump_ref[3] = {M.last_virtual, r_kin, r_ay};
    double ref, residual, step, threshold_ay_alone, rate;
    int code = 0, kinematic_trusted, virtual_trusted, ay_alone, exceeded, jump = 0, gain, k;
    int jump_trusted[3];

    /* which rear wheel the stability control brakes: a braked wheel turns slower, so the kinematic
     * yaw rate can only err towards its side (0 unknown: both, the driver, anti-lock, large |ay|) */
    if (braked || hard) {
        const int side = hard ? 0 : (R(brake_torque_rl) > 0.0) - (R(brake_torque_rr) > 0.0);
        M.kinematic_bias = M.kinematic_hold <= 0.0 || M.kinematic_bias == side ? side : 0;
    }
    M.kinematic_hold = (braked || hard) ? R(kinematic_hold_time) : fmax(M.kinematic_hold - h, 0.0);
    M.hard_hold = hard ? R(kinematic_hold_time) : fmax(M.hard_hold - h, 0.0);
    M.virtual_hold = B(yaw_rate_virtual_valid) ? fmax(M.virtual_hold - h, 0.0) : R(virtual_valid_hold_time);
    virtual_trusted = M.virtual_hold <= 0.0;
    kinematic_trusted = M.kinematic_hold <= 0.0;
    ay_alone = !kinematic_trusted && M.hard_hold <= 0.0;
    jump_trusted[0] = virtual_trusted && (reference == MONITOR_REFERENCE_VIRTUAL || B(virtual_reference));
    jump_trusted[1] = kinematic_trusted && reference != MONITOR_REFERENCE_LATERAL_ACCELERATION && reference != MONITOR_REFERENCE_VIRTUAL;
    jump_trusted[2] = !ay_failed && (reference == MONITOR_REFERENCE_LATERAL_ACCELERATION
                                     || reference == MONITOR_REFERENCE_KINEMATIC_AND_LATERAL_ACCELERATION);
    /* activity of ay: peak hold of the rate of ay through the lag ay_activity_filter_time,
     * decaying with ay_activity_time */
    if (h > 0.0) {
        const double ay_f = vs_lag(M.ay_filtered, ay, R(ay_activity_filter_time), h);
        M.ay_activity = fmax(fabs(ay_f - M.ay_filtered) / h, M.ay_activity * exp(-h / R(ay_activity_time)));
        M.ay_filtered = ay_f;
    } else {
        M.ay_filtered = ay;
    }
    threshold_ay_alone = threshold + R(residual_threshold_ay_rate) * M.ay_activity;
    gain = gain_check(c, h, r_ay, B(virtual_reference) && virtual_trusted && !ay_failed
                                  && reference == MONITOR_REFERENCE_KINEMATIC_AND_LATERAL_ACCELERATION);
    gain |= gain_transient_check(c, h, braked, B(virtual_reference) && virtual_trusted
                                                && reference == MONITOR_REFERENCE_KINEMATIC_AND_LATERAL_ACCELERATION);
    R(yaw_rate_kinematic_corrected) = r_kin_c;
    /* roughness of the kinematic yaw rate: its steps beyond yaw_acceleration_max h, averaged */
    if (h > 0.0)
        M.kinematic_noise = vs_lag(M.kinematic_noise, fmax(fabs(r_kin - M.previous_kinematic) - R(yaw_acceleration_max) * h, 0.0),
                                   R(kinematic_noise_time_constant), h);
    M.previous_kinematic = r_kin;
    R(yaw_rate_kinematic_noise) = M.kinematic_noise;

    /* filtered residuals against each reference (the sensor's last valid value) */
    if (h > 0.0) {
        M.residual_filtered[0] = vs_lag(M.residual_filtered[0], M.last_sensor - M.last_virtual, tau, h);
        M.residual_filtered[1] = vs_lag(M.residual_filtered[1], M.last_sensor - r_kin_c, tau, h);
        M.residual_filtered[2] = vs_lag(M.residual_filtered[2], M.last_sensor - r_ay, tau, h);
    } else {
        M.residual_filtered[0] = M.last_sensor - M.last_virtual;
        M.residual_filtered[1] = M.last_sensor - r_kin_c;
        M.residual_filtered[2] = M.last_sensor - r_ay;
    }
    switch (reference) {
    case MONITOR_REFERENCE_KINEMATIC:
    case MONITOR_REFERENCE_KINEMATIC_AND_LATERAL_ACCELERATION:
        ref = r_kin_c; residual = M.residual_filtered[1]; break;
    case MONITOR_REFERENCE_LATERAL_ACCELERATION: ref = r_ay; residual = M.residual_filtered[2]; break;
    default: ref = M.last_virtual; residual = M.residual_filtered[0]; break;
    }
    R(yaw_rate_residual) = residual;
    switch (reference) {
    case MONITOR_REFERENCE_KINEMATIC:     /* alone, it is not trusted on a rough road either */
        exceeded = kinematic_trusted && M.kinematic_noise <= R(kinematic_noise_threshold) && fabs(residual) > threshold;
        break;
    case MONITOR_REFERENCE_LATERAL_ACCELERATION:
        exceeded = fabs(residual) > threshold; break;
    case MONITOR_REFERENCE_KINEMATIC_AND_LATERAL_ACCELERATION:
        if (ay_failed) {   /* the kinematic reference alone, as with reference kinematic (the virtual sensor
                            * does not see the yaw moment of stability braking: no confirmation) */
            exceeded = kinematic_trusted && M.kinematic_noise <= R(kinematic_noise_threshold)
                       && fabs(M.residual_filtered[1]) > threshold;
            break;
        }
        exceeded = kinematic_trusted ? fabs(M.residual_filtered[1]) > threshold && fabs(M.residual_filtered[2]) > threshold
                 : ay_alone && one_sided(M.kinematic_bias, M.residual_filtered[1], M.residual_filtered[2],
                                         threshold, threshold_ay_alone);
        break;
    default: exceeded = virtual_trusted && fabs(residual) > threshold; break;
    }

    if (B(monitor_reset)) {
        M.debounce = 0.0;
        M.fault = 0;
        M.latched = 0;
        M.anchored = 0;
    }
    if (!B(yaw_rate_sensor_valid)) code |= ESP_FAULT_QUALIFIER;
    if (!isfinite(raw) || fabs(raw) >= R(sensor_range)) code |= ESP_FAULT_RANGE;
    if (!(code & (ESP_FAULT_RANGE | ESP_FAULT_QUALIFIER))) {
        /* noise: sample-to-sample steps beyond what yaw_acceleration_max allows, averaged */
        const double change = M.have_previous && h > 0.0 ? raw - M.previous_sensor : 0.0;
        step = fmax(fabs(change) - R(yaw_acceleration_max) * h, 0.0);
        M.noise = h > 0.0 ? vs_lag(M.noise, step, R(noise_time_constant), h) : 0.0;
        M.previous_sensor = raw;
        M.have_previous = 1;
        if (M.noise > R(noise_threshold)) code |= ESP_FAULT_NOISE;
        jump = jump_check(c, h, change, jump_ref, jump_trusted);
    } else {
        M.have_previous = 0;
        M.jump_left = 0.0;
    }
    for (k = 0; k < 3; k++) M.previous_reference[k] = jump_ref[k];
    M.have_previous_reference = 1;
    R(yaw_rate_noise) = M.noise;
    if (v > R(monitor_min_speed) && !(code & (ESP_FAULT_RANGE | ESP_FAULT_QUALIFIER))) {
        if (!M.anchored || fabs(raw - M.stuck_anchor) > R(stuck_tolerance)) {
            M.stuck_anchor = raw;
            M.ref_min = M.ref_max = ref;
            M.anchored = 1;
        } else {
            if (ref < M.ref_min) M.ref_min = ref;
            if (ref > M.ref_max) M.ref_max = ref;
            if (M.ref_max - M.ref_min > R(stuck_excitation)) code |= ESP_FAULT_STUCK;
        }
        if (exceeded) code |= ESP_FAULT_RESIDUAL;
        if (jump) code |= ESP_FAULT_JUMP;
        if (gain) code |= ESP_FAULT_GAIN;
    } else {
        M.anchored = 0;
    }
    if (B(monitor_reset)) code = 0;

    /* up/down counter; while a jump (beyond any car's yaw acceleration) is confirmed it counts up
     * faster, to debounce_time within jump_debounce_time */
    rate = !code ? -1.0 : code & ESP_FAULT_JUMP ? fmax(R(debounce_time) / R(jump_debounce_time), 1.0) : 1.0;
    M.debounce = vs_clamp(M.debounce + rate * h, 0.0, R(debounce_time));
    /* the sensor itself says its value is invalid: no debouncing, faulty at this sample */
    if (code & ESP_FAULT_QUALIFIER) M.debounce = R(debounce_time);
    /* reached within half a sample (the counter sums steps of h); an empty counter never is, however
     * coarse the step */
    if (M.debounce > 0.0 && M.debounce >= R(debounce_time) - 0.5 * fmin(h, R(debounce_time))) M.fault = 1;
    else if (M.debounce <= 0.0) M.fault = 0;
    if (M.fault && I(yaw_rate_source) == YAW_RATE_SOURCE_AUTO) M.latched = 1;

    I(fault_code) = code;
    B(sensor_fault) = M.fault ? fmi2True : fmi2False;
    B(limp_home) = M.latched ? fmi2True : fmi2False;
}

/* ---- the stages of one update, in order ---------------------------------- */

/* Stage 0: the inputs the stages share, finite (a model never trusts its inputs). */
static void read_inputs(VsInstance *c, double w[4])
{
    /* a value the sensor flags invalid is not used: the last valid one is kept */
    if (isfinite(R(yaw_rate_sensor)) && B(yaw_rate_sensor_valid)) M.last_sensor = R(yaw_rate_sensor);
    if (isfinite(R(yaw_rate_virtual))) M.last_virtual = R(yaw_rate_virtual);
    w[0] = finite_or(R(wheel_speed_fl), 0.0);
    w[1] = finite_or(R(wheel_speed_fr), 0.0);
    w[2] = finite_or(R(wheel_speed_rl), 0.0);
    w[3] = finite_or(R(wheel_speed_rr), 0.0);
}

/* Stage 1: vehicle speed (the rear wheels' mean; under braking the fastest wheel, the one
 * that slips least, of the rear wheels only while a drive torque is requested) and the
 * kinematic yaw rate from the rear wheels. */
static double estimate_speed(VsInstance *c, const double w[4])
{
    const double radius = R(rolling_radius);
    const int braking = driver_brakes(c) || M.stability_braking;
    /* under drive torque a driven (front) wheel may spin: only the rear wheels count */
    const int driving = finite_or(R(drive_torque_request), 0.0) > 0.0;
    const double rear_max = fmax(w[2], w[3]);
    double v = radius * (braking ? (driving ? rear_max : fmax(fmax(w[0], w[1]), rear_max)) : 0.5 * (w[2] + w[3]));
    if (v < 0.0) v = 0.0;
    R(vehicle_speed) = v;
    R(yaw_rate_kinematic) = radius * (w[3] - w[2]) / R(track_rear);
    return v;
}

/* Whether the rear wheels may not roll freely: 2 the driver brakes or, at the last update, a rear
 * wheel was under anti-lock control; 1 a rear wheel was braked by the stability control; 0 free. */
static int rear_wheels_braked(const VsInstance *c)
{
    if (driver_brakes(c) || M.abs_active[2] || M.abs_active[3]) return 2;
    return R(brake_torque_rl) > 0.0 || R(brake_torque_rr) > 0.0;
}

/* Stage 3: the reference yaw rate, limited by friction and lagged. */
static double reference_yaw_rate(VsInstance *c, double h, double v)
{
    const double delta = finite_or(R(steering_wheel_angle), 0.0) / R(steering_ratio);
    const double limit = R(mu_estimate) * GRAVITY / (v > 1.0 ? v : 1.0);
    double r_ref = v * delta / (R(wheelbase) + R(understeer_gradient) * v * v);
    r_ref = vs_clamp(r_ref, -limit, limit);
    M.r_ref = h > 0.0 ? vs_lag(M.r_ref, r_ref, R(reference_time_constant), h) : r_ref;
    R(yaw_rate_reference) = M.r_ref;
    return M.r_ref;
}

/* Whether an axle's wheels roll freely and have done so for need [s], advancing its timer *t by h:
 * not while braked, nor while |ay_sensor| is beyond kinematic_ay_max or not finite (an inner wheel
 * may lift); each of these restarts the timer.  Timers summed from steps: within half a step counts
 * as reached. */
static int axle_free(VsInstance *c, double h, int braked, double *t, double need)
{
    if (braked || !(fabs(R(ay_sensor)) <= R(kinematic_ay_max))) {
        *t = 0.0;
        return 0;
    }
    *t += h;
    return *t >= need - 0.5 * h;
}

/* Whether a wheel turning at w still slips under braking: (v - w rolling_radius) / v beyond
 * abs_slip_apply (the anti-lock braking's re-apply threshold), v = vehicle_speed; a released wheel
 * that has not yet spun up again, or a non-finite speed. */
static int wheel_slipping(const VsInstance *c, double w)
{
    const double v = R(vehicle_speed);
    return !isfinite(w) || (v > 1.0 && (v - w * R(rolling_radius)) / v > R(abs_slip_apply));
}

/* The front wheels' kinematic yaw rate, rolling_radius (w_fr - w_fl) / (track_front cos delta):
 * both front wheels steer by delta, so the difference of their speeds along their headings is
 * r track_front cos delta, whatever the sideslip. */
static double front_kinematic(const VsInstance *c)
{
    const double delta = finite_or(R(steering_wheel_angle), 0.0) / R(steering_ratio);
    return R(rolling_radius) * (finite_or(R(wheel_speed_fr), 0.0) - finite_or(R(wheel_speed_fl), 0.0))
           / (R(track_front) * cos(delta));
}

/* Stage 4a, over the step h: the braked-axle kinematic yaw rate (braked_axle_kinematic).  On an
 * estimated yaw rate, while the controller brakes one axle's wheel (at the last update: stability
 * braking on oversteer or traction-control braking at the front, stability braking on understeer
 * at the rear) and for braked_axle_kinematic_hold_time after, as long as the other axle's wheels
 * roll freely (the rear ones for braked_axle_kinematic_rear_free_time already: a rear wheel released
 * from stability braking on low friction spins up again first; the front ones from their last
 * update on, braked_axle_kinematic_front_free_time 0 by default), the controller uses that axle's
 * kinematic yaw rate: the rear one corrected for load transfer (yaw_rate_kinematic_corrected), the
 * front one as it is (yaw_rate_kinematic_front).  A braked
 * wheel turns slower than the car moves (a spinning one faster) and misleads an observer reading
 * the wheel speeds: on low friction the controller then braked on, into a spin the other way.
 * Free: no driver braking beyond braking_threshold and no anti-lock control on the axle, no brake
 * torque on it, at the front also no traction control and neither wheel still slipping (beyond
 * abs_slip_apply against vehicle_speed: a released wheel that has not spun up again), and
 * |ay_sensor| within kinematic_ay_max.
 * Both holds are never set at once (a braked axle is not free).  The front kinematic yaw rate is
 * used uncorrected: with the rear's load-transfer correction it read about 4 deg/s low in the
 * plant's sliding turns on friction 0.5; a drive torque below the traction control's slip target
 * still counts as free (the driven front wheels' drive slips then differ a little).  Returns 1
 * (rear kinematic), 2 (front kinematic) or 0 (the estimate); the switch keeps the controller's
 * state (integral, activation). */
static int braked_axle_kinematic(VsInstance *c, double h)
{
    const int on = h > 0.0 && estimated_yaw_rate(c) && B(braked_axle_kinematic);
    const int front_braked = M.stability_front || R(asr_brake_torque_fl) > 0.0 || R(asr_brake_torque_fr) > 0.0;
    const int rear_braked = M.stability_rear;
    const int rear_free = axle_free(c, h, rear_wheels_braked(c) != 0, &M.rear_free_time,
                                    R(braked_axle_kinematic_rear_free_time));
    const int front_free = axle_free(c, h, driver_brakes(c) || M.abs_active[0] || M.abs_active[1] || B(asr_active)
                                     || R(brake_torque_fl) > 0.0 || R(brake_torque_fr) > 0.0
                                     || wheel_slipping(c, R(wheel_speed_fl)) || wheel_slipping(c, R(wheel_speed_fr)),
                                     &M.front_free_time,
                                     R(braked_axle_kinematic_front_free_time));
    int k;
    /* hold[0]: the front braked (rear kinematic), hold[1]: the rear braked (front kinematic) */
    const int braked[2] = {front_braked, rear_braked}, usable[2] = {on && rear_free, on && front_free};
    for (k = 0; k < 2; k++) {
        if (braked[k] && usable[k]) M.braked_axle_hold[k] = R(braked_axle_kinematic_hold_time);
        else M.braked_axle_hold[k] = usable[k] ? fmax(M.braked_axle_hold[k] - h, 0.0) : 0.0;
    }
    k = usable[0] && (braked[0] || M.braked_axle_hold[0] > 0.5 * h) ? 1
        : usable[1] && (braked[1] || M.braked_axle_hold[1] > 0.5 * h) ? 2 : 0;
    B(braked_axle_kinematic_active) = k ? fmi2True : fmi2False;
    return k;
}

/* Stage 4: the yaw rate the controller uses; a new source restarts the controller.  An estimated
 * yaw rate while the driver brakes on split friction (abs_split_friction) is not trusted to read
 * low: towards the high-friction side, the controller uses the larger of it and the
 * lateral-acceleration yaw rate ay_reference_factor ay_sensor / v (which reads low, not high,
 * while the car begins to spin: ay / v = r + d(sideslip)/dt). */
static double select_yaw_rate(VsInstance *c, double h, double v)
{
    double r;
    switch (I(yaw_rate_source)) {
    case YAW_RATE_SOURCE_VIRTUAL: r = M.last_virtual; break;
    case YAW_RATE_SOURCE_AUTO: r = M.latched ? M.last_virtual : M.last_sensor; break;
    default: r = M.last_sensor; break;
    }
    if (split_friction_measures(c)) {
        const double r_ay = R(ay_reference_factor) * finite_or(R(ay_sensor), 0.0) / (v > 1.0 ? v : 1.0);
        r = M.split_side * fmax(M.split_side * r, M.split_side * r_ay);
    }
    switch (braked_axle_kinematic(c, h)) {
    case 1: r = R(yaw_rate_kinematic_corrected); break;
    case 2: r = R(yaw_rate_kinematic_front); break;
    default: break;
    }
    R(yaw_rate_used) = r;
    if (M.latched != M.last_limp_home) {
        M.active = 0;
        M.integral = 0.0;
        M.last_limp_home = M.latched;
    }
    return r;
}

/* Stage 5: the yaw-moment controller on the error e, with hysteresis, dead band and an
 * integral that does not wind up while the moment is limited. */
static double yaw_moment(VsInstance *c, double h, double v, double e)
{
    double mz = 0.0;
    if (B(enabled) && v >= R(min_speed)) {
        if (!M.active && fabs(e) > R(activation_threshold)) M.active = 1;
        else if (M.active && fabs(e) < R(deactivation_threshold)) M.active = 0;
    } else {
        M.active = 0;
    }
    if (M.active) {
        double edb = e > 0.0 ? fmax(e - R(dead_band), 0.0) : fmin(e + R(dead_band), 0.0);
        double integ = M.integral + edb * h, mmax = R(yaw_moment_max);
        /* an estimated yaw rate under anti-lock braking on split friction: the gains times
         * split_friction_virtual_gain (the estimate may read the yaw low there) */
        const double gain = split_friction_measures(c) ? R(split_friction_virtual_gain) : 1.0;
        const double kp = gain * R(yaw_kp), ki = gain * R(yaw_ki);
        double u = kp * edb + ki * integ;
        if (!((u > mmax && edb > 0.0) || (u < -mmax && edb < 0.0))) M.integral = integ;
        mz = vs_clamp(kp * edb + ki * M.integral, -mmax, mmax);
    } else {
        M.integral = 0.0;
    }
    R(yaw_moment_demand) = mz;
    B(esp_active) = M.active ? fmi2True : fmi2False;
    return mz;
}

/* Stage 6: brake allocation, the driver's demand split by brake_balance plus the differential
 * braking for mz (front wheel when oversteering, rear when understeering).  While the driver
 * brakes, the moment comes first from releasing the wheels of the other side (front first: on
 * split friction it is their brake force that yaws the car), then from braking this side. */
static void allocate_brakes(VsInstance *c, double mz, int oversteer, double tq[4])
{
    const double driver = finite_or(R(brake_demand), 0.0), demand = driver > 0.0 ? driver : 0.0;
    const double dt_stab = 2.0 * fabs(mz) / R(track) * R(rolling_radius);
    int k;
    M.stability_front = 0;
    M.stability_rear = 0;
    tq[0] = tq[1] = 0.5 * R(brake_balance) * demand;
    tq[2] = tq[3] = 0.5 * (1.0 - R(brake_balance)) * demand;
    if (M.gma_wheel >= 0) tq[M.gma_wheel] = fmin(tq[M.gma_wheel], M.gma_limit);   /* stage 7b */
    if (dt_stab > 0.0) {
        const int left = mz > 0.0;
        const int other[2] = {left ? 1 : 0, left ? 3 : 2};
        double rest = dt_stab;
        for (k = 0; k < 2 && rest > 0.0; k++) {
            double cut = fmin(tq[other[k]], rest);
            tq[other[k]] -= cut;
            rest -= cut;
        }
        tq[oversteer ? (left ? 0 : 1) : (left ? 2 : 3)] += rest;
        M.stability_front = oversteer && rest > 0.0;
        M.stability_rear = !oversteer && rest > 0.0;
    }
    M.stability_braking = dt_stab > 0.0;
    for (k = 0; k < 4; k++) tq[k] = vs_clamp(tq[k], 0.0, R(brake_torque_max));
}

/* PI with a one-sided integral: integrates e over h within [0, limit / ki] and returns
 * kp e + ki integral, within [0, limit]. */
static double one_sided_pi(double *integral, double e, double h, double kp, double ki, double limit)
{
    *integral = vs_clamp(*integral + e * h, 0.0, ki > 0.0 ? limit / ki : 0.0);
    return vs_clamp(kp * e + ki * *integral, 0.0, limit);
}

/* Stage 8, traction control over the step h (front-wheel drive): the drive slip of each front
 * wheel against the vehicle speed v from the rear wheels; the drive torque is reduced while the
 * less-slipping driven wheel slips beyond asr_slip_target, and a driven wheel slipping beyond
 * asr_brake_slip and by asr_brake_slip_difference beyond the other is braked (on split friction the spinning wheel is held and the other one
 * drives).  Adds the traction brake torques to tq[0..1] and sets drive_torque. */
static void traction_control(VsInstance *c, double h, double v, const double w[4], double tq[4])
{
    const double request = fmax(finite_or(R(drive_torque_request), 0.0), 0.0);
    const double vref = v > 1.0 ? v : 1.0;     /* slip of a crawling car: against 1 m/s */
    double slip[2], brake[2] = {0.0, 0.0}, reduction = 0.0;
    int k;
    for (k = 0; k < 2; k++) slip[k] = (w[k] * R(rolling_radius) - v) / vref;
    R(drive_slip_fl) = slip[0];
    R(drive_slip_fr) = slip[1];
    if (B(asr_enabled) && request > 0.0) {
        reduction = one_sided_pi(&M.asr_integral, fmin(slip[0], slip[1]) - R(asr_slip_target), h,
                                 R(asr_torque_kp), R(asr_torque_ki), request);
        for (k = 0; k < 2; k++) {
            /* beyond asr_brake_slip, and by asr_brake_slip_difference beyond the other wheel */
            const double e = fmin(slip[k] - R(asr_brake_slip), slip[k] - slip[1 - k] - R(asr_brake_slip_difference));
            brake[k] = one_sided_pi(&M.asr_brake_integral[k], e, h,
                                    R(asr_brake_kp), R(asr_brake_ki), R(asr_brake_torque_max));
            tq[k] = fmin(tq[k] + brake[k], R(brake_torque_max));
        }
    } else {
        M.asr_integral = 0.0;
        M.asr_brake_integral[0] = M.asr_brake_integral[1] = 0.0;
    }
    R(asr_brake_torque_fl) = brake[0];
    R(asr_brake_torque_fr) = brake[1];
    B(asr_active) = (reduction > 0.0 || brake[0] > 0.0 || brake[1] > 0.0) ? fmi2True : fmi2False;
    R(drive_torque) = request - reduction;
}

/* Outputs after a step h (h = 0 at initialisation): the stages in order, then anti-lock
 * braking (stage 7) on the allocated torques, then traction control (stage 8). */
static void update(VsInstance *c, double h)
{
    double w[4], tq[4], v, r_ref, r, e, mz;
    read_inputs(c, w);
    v = estimate_speed(c, w);
    R(yaw_rate_kinematic_front) = front_kinematic(c);   /* a function of this step's inputs: once */
    monitor(c, h, v, R(yaw_rate_kinematic), rear_wheels_braked(c));
    r_ref = reference_yaw_rate(c, h, v);
    r = select_yaw_rate(c, h, v);
    e = r_ref - r;
    mz = yaw_moment(c, h, v, e);
    allocate_brakes(c, mz, e * r < 0.0, tq);   /* oversteer: yaws more than, or against, the reference */
    B(abs_active) = anti_lock(c, h, v, w, tq) ? fmi2True : fmi2False;
    traction_control(c, h, v, w, tq);
    R(brake_torque_fl) = tq[0];
    R(brake_torque_fr) = tq[1];
    R(brake_torque_rl) = tq[2];
    R(brake_torque_rr) = tq[3];
}

fmi2Status model_initialize(VsInstance *c)
{
    int k;
    fmi2Status s = check_parameters(c);
    if (s != fmi2OK) return s;
    M.active = 0;
    M.r_ref = 0.0;
    M.integral = 0.0;
    M.stability_braking = 0;
    M.braked_axle_hold[0] = M.braked_axle_hold[1] = 0.0;
    M.rear_free_time = M.front_free_time = 0.0;
    M.stability_front = 0;
    M.stability_rear = 0;
    M.last_limp_home = 0;
    M.last_sensor = 0.0;
    M.last_virtual = 0.0;
    M.debounce = 0.0;
    M.fault = 0;
    M.latched = 0;
    M.anchored = 0;
    M.stuck_anchor = M.ref_min = M.ref_max = 0.0;
    M.kinematic_hold = M.hard_hold = 0.0;
    M.kinematic_bias = 0;
    M.virtual_hold = B(yaw_rate_virtual_valid) ? 0.0 : R(virtual_valid_hold_time);
    M.ay_activity = 0.0;
    M.kinematic_noise = 0.0;
    M.previous_kinematic = 0.0;
    M.ay_filtered = 0.0;
    M.residual_filtered[0] = M.residual_filtered[1] = M.residual_filtered[2] = 0.0;
    M.noise = 0.0;
    M.previous_sensor = 0.0;
    M.have_previous = 0;
    M.previous_reference[0] = M.previous_reference[1] = M.previous_reference[2] = 0.0;
    M.have_previous_reference = 0;
    M.jump_left = M.jump_size = 0.0;
    M.ay_previous = finite_or(R(ay_sensor), 0.0);
    M.ay_frozen_time = 0.0;
    M.gain_filtered[0] = M.gain_filtered[1] = M.gain_filtered[2] = 0.0;
    M.gain_transient_filtered[0] = M.gain_transient_filtered[1] = M.gain_transient_filtered[2] = 0.0;
    for (k = 0; k < 3; k++) {
        M.jump_residual[k] = M.jump_residual_before[k] = 0.0;
        M.jump_usable[k] = 0;
    }
    for (k = 0; k < 4; k++) {
        M.abs_gain[k] = 1.0;
        M.abs_active[k] = 0;
    }
    M.abs_cycled[0] = M.abs_cycled[1] = 0;
    M.gma_wheel = -1;
    M.gma_limit = 0.0;
    M.split_friction = 0;
    M.split_side = 0;
    M.split_age = 0.0;
    M.abs_reference_speed = 0.0;
    M.asr_integral = 0.0;
    M.asr_brake_integral[0] = M.asr_brake_integral[1] = 0.0;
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
