/* FaultInjector: applies one sensor fault to signal_in while
 * start_time <= t < start_time + duration; signal_valid is the signal
 * qualifier a sensor sends on a bus, false during dropout, nan and invalid
 * faults.  Outputs at a communication point
 * are computed from the input held over the step just taken (in a
 * Gauss-Seidel master that is the upstream output at the same point). */
#include <math.h>
#include "vs_fmu.h"

/* fault_type is a FaultType (generated in model_vars.h from the model description, which also
 * generates the check that it is one of the items). */

/* Keep the ring-buffer indices in range whatever the state holds (a restored
 * FMU state is data from outside). */
static void sanitize_history(VsInstance *c)
{
    if (M.hist_head < 0 || M.hist_head >= FI_HISTORY) M.hist_head = 0;
    if (M.hist_len < 0 || M.hist_len > FI_HISTORY) M.hist_len = 0;
}

static void push_history(VsInstance *c, double t, double u)
{
    int k;
    sanitize_history(c);
    k = (M.hist_head + M.hist_len) % FI_HISTORY;
    if (M.hist_len == FI_HISTORY) {
        M.hist_head = (M.hist_head + 1) % FI_HISTORY;
        k = (M.hist_head + M.hist_len - 1) % FI_HISTORY;
    } else {
        M.hist_len++;
    }
    M.hist_t[k] = t;
    M.hist_u[k] = u;
}

/* Input at time tq from the history, linearly interpolated. */
static double delayed(VsInstance *c, double tq)
{
    int j, k0 = M.hist_head;
    if (M.hist_len == 0) return R(signal_in);
    if (tq < M.hist_t[k0]) {
        if (M.hist_len == FI_HISTORY && !M.delay_warned) {
            vs_log(c, fmi2Warning, VS_LOG_WARNING,
                   "delay fault: %g s exceeds the %d samples kept; the oldest sample is used",
                   R(magnitude), FI_HISTORY);
            M.delay_warned = 1;
        }
        return M.hist_u[k0];
    }
    for (j = M.hist_len - 1; j > 0; j--) {
        int k = (M.hist_head + j) % FI_HISTORY, kp = (M.hist_head + j - 1) % FI_HISTORY;
        if (M.hist_t[kp] <= tq) {
            double dt = M.hist_t[k] - M.hist_t[kp];
            double w = dt > 0.0 ? (tq - M.hist_t[kp]) / dt : 1.0;
            return M.hist_u[kp] + w * (M.hist_u[k] - M.hist_u[kp]);
        }
    }
    return M.hist_u[k0];
}

static int is_active(const VsInstance *c, double t)
{
    if (I(fault_type) == FAULT_TYPE_NONE || t < R(start_time)) return 0;
    return R(duration) <= 0.0 || t < R(start_time) + R(duration);
}

/* What signal_out carries while the sensor's value is lost (nan) or flagged invalid: what a
 * bus would carry, never a NaN unless substitute asks for the raw NaN of a nan fault. */
static double substitute(const VsInstance *c, int nan_fault)
{
    switch (I(substitute)) {
    case SUBSTITUTE_VALUE: return R(substitute_value);
    case SUBSTITUTE_NAN: return nan_fault ? NAN : M.last_healthy;
    default: return M.last_healthy;
    }
}

static void update_output(VsInstance *c, double t)
{
    double u = R(signal_in), y = u;
    int active = is_active(c, t), valid = 1;
    push_history(c, t, u);
    if (active) {
        switch (I(fault_type)) {
        case FAULT_TYPE_STUCK_VALUE: y = R(magnitude); break;
        case FAULT_TYPE_STUCK_LAST: y = M.last_healthy; break;
        case FAULT_TYPE_OFFSET: y = u + R(magnitude); break;
        case FAULT_TYPE_DRIFT: y = u + R(magnitude) * (t - R(start_time)); break;
        case FAULT_TYPE_GAIN: y = u * R(magnitude); break;
        case FAULT_TYPE_NOISE: y = u + R(magnitude) * vs_rng_normal(&M.rng); break;
        case FAULT_TYPE_DROPOUT: y = 0.0; valid = 0; break;
        case FAULT_TYPE_DELAY: y = delayed(c, t - R(magnitude)); break;
        case FAULT_TYPE_NAN: y = substitute(c, 1); valid = 0; break;
        case FAULT_TYPE_INVALID: y = substitute(c, 0); valid = 0; break;
        default: break;
        }
    } else {
        M.last_healthy = u;
    }
    R(signal_out) = y;
    B(fault_active) = active ? fmi2True : fmi2False;
    B(signal_valid) = valid ? fmi2True : fmi2False;
}

fmi2Status model_initialize(VsInstance *c)
{
    if (I(fault_type) == FAULT_TYPE_DELAY && R(magnitude) < 0.0)
        return vs_error(c, "parameter magnitude = %g: a delay must be >= 0 s", R(magnitude));
    if (I(fault_type) == FAULT_TYPE_NOISE && R(magnitude) < 0.0)
        return vs_error(c, "parameter magnitude = %g: a noise standard deviation must be >= 0",
                        R(magnitude));
    vs_rng_seed(&M.rng, (uint64_t)(int64_t)I(seed));
    M.last_healthy = R(signal_in);
    M.hist_head = 0;
    M.hist_len = 0;
    M.delay_warned = 0;
    update_output(c, c->st.time);
    return fmi2OK;
}

fmi2Status model_do_step(VsInstance *c, fmi2Real h)
{
    update_output(c, c->st.time + h);
    return fmi2OK;
}

void model_release(VsInstance *c)
{
    (void)c;
}
