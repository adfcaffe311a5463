/* Driver: plays back a scenario table (steering-wheel angle, speed target,
 * speed-control flag, brake demand: linear interpolation in time, held after
 * the last row), holds the speed target with a PI controller, optionally
 * steers along a reference path (pure pursuit), and gives the road height and
 * friction under each wheel from a road table by distance travelled (front
 * wheels at the distance s, rear wheels at s - wheelbase), and the road's bank
 * (cross-slope) angle under the car: the mean of the table's bank_angle at
 * the two axles (an optional column; a table without it is a level road).
 *
 * Speed controller: u = speed_kp * e + speed_ki * integral(e), e = vx_target -
 * vx, active while the scenario's speed_control >= 0.5 (the integral is held
 * while coasting).  u > 0 is drive torque, limited to drive_torque_max; u < 0
 * is brake torque added to the scenario's brake_demand when
 * speed_control_brakes (limited to speed_brake_max), otherwise clipped to
 * zero.  Anti-windup by conditional integration: the integral does not grow
 * while u is saturated in the direction of the error.
 *
 * Outputs at a communication point come from the inputs held over the step
 * just taken (vx integrated to the distance, the position used for steering). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "vs_fmu.h"
#include "vs_numerics.h"
#include "driver_path.h"

static const char *const SCENARIO_COLUMNS[SC_NCOLS] = {"time", "steering_wheel_angle", "vx_target",
                                                       "speed_control", "brake_demand"};
static const char *const PATH_COLUMNS[PA_NCOLS] = {"x", "y"};
static const char *const ROAD_COLUMNS[RD_NCOLS] = {"distance", "height_left", "height_right",
                                                   "friction_left", "friction_right", "bank_angle"};

/* Load the table named by the String parameter `param` (value `file`).  An
 * empty `file` takes `default_name` from the FMU's resources folder when it is
 * there (an FMU packaged with its scenario, e.g. for SSP), and no table
 * otherwise. */
static fmi2Status load_table(VsInstance *c, const char *param, const char *file,
                             const char *default_name, const char *const *names, int ncols,
                             int nrequired, DrvTable *t)
{
    char path[VS_STRLEN], err[VS_STRLEN];
    if (!file[0]) {
        FILE *f;
        if (!c->resource_dir || vs_resolve_path(c, default_name, path) != 0) return fmi2OK;
        f = fopen(path, "r");
        if (!f) return fmi2OK;
        fclose(f);
        file = default_name;
    }
    if (vs_resolve_path(c, file, path) != 0)
        return vs_error(c, "parameter %s = '%s': the path is too long", param, file);
    if (drv_csv_load_optional(path, names, ncols, nrequired, t, err, sizeof err) != 0)
        return vs_error(c, "parameter %s: file '%s': %s", param, path, err);
    return fmi2OK;
}

static fmi2Status table_error(VsInstance *c, const char *param, const char *file, const char *err)
{
    char path[VS_STRLEN];
    if (vs_resolve_path(c, file, path) != 0) strcpy(path, file);
    return vs_error(c, "parameter %s: file '%s': %s", param, path, err);
}

static fmi2Status load_tables(VsInstance *c)
{
    ModelResources *r = &c->res;
    char err[VS_STRLEN];
    fmi2Status s;
    int k;

    s = load_table(c, "scenario_file", S(scenario_file), "scenario.csv", SCENARIO_COLUMNS, SC_NCOLS, SC_NCOLS,
                   &r->scenario);
    if (s != fmi2OK) return s;
    if (r->scenario.nrows > 0) {
        if (drv_csv_check_increasing(&r->scenario, SC_TIME, "time", err, sizeof err) != 0 ||
            drv_csv_check_range(&r->scenario, SC_VX_TARGET, "vx_target", 0.0, HUGE_VAL, err,
                                sizeof err) != 0 ||
            drv_csv_check_range(&r->scenario, SC_SPEED_CONTROL, "speed_control", 0.0, 1.0, err,
                                sizeof err) != 0 ||
            drv_csv_check_range(&r->scenario, SC_BRAKE, "brake_demand", 0.0, HUGE_VAL, err,
                                sizeof err) != 0)
            return table_error(c, "scenario_file", S(scenario_file), err);
    }

    s = load_table(c, "road_file", S(road_file), "road.csv", ROAD_COLUMNS, RD_NCOLS, RD_NREQUIRED, &r->road);
    if (s != fmi2OK) return s;
    if (r->road.nrows > 0) {
        if (drv_csv_check_increasing(&r->road, RD_DISTANCE, "distance", err, sizeof err) != 0 ||
            drv_csv_check_range(&r->road, RD_MU_L, "friction_left", 0.0, HUGE_VAL, err,
                                sizeof err) != 0 ||
            drv_csv_check_range(&r->road, RD_MU_R, "friction_right", 0.0, HUGE_VAL, err,
                                sizeof err) != 0 ||
            drv_csv_check_range(&r->road, RD_BANK, "bank_angle", -0.5, 0.5, err, sizeof err) != 0)
            return table_error(c, "road_file", S(road_file), err);
    }

    s = load_table(c, "path_file", S(path_file), "path.csv", PATH_COLUMNS, PA_NCOLS, PA_NCOLS, &r->path);
    if (s != fmi2OK) return s;
    if (r->path.nrows > 0) {
        if (r->path.nrows < 2)
            return table_error(c, "path_file", S(path_file),
                               "a path needs at least two points");
        r->path_s = (double *)malloc((size_t)r->path.nrows * sizeof *r->path_s);
        if (!r->path_s) return vs_error(c, "parameter path_file: out of memory");
        k = drv_path_arclength(r->path.col[PA_X], r->path.col[PA_Y], r->path.nrows, r->path_s);
        if (k >= 0) {
            snprintf(err, sizeof err, "lines %d and %d: the points coincide (zero-length segment)",
                     r->path.row_line[k], r->path.row_line[k + 1]);
            return table_error(c, "path_file", S(path_file), err);
        }
        r->path_mid = (double *)malloc((size_t)(r->path.nrows - 1) * sizeof *r->path_mid);
        r->path_theta = (double *)malloc((size_t)(r->path.nrows - 1) * sizeof *r->path_theta);
        if (!r->path_mid || !r->path_theta) return vs_error(c, "parameter path_file: out of memory");
        drv_path_headings(r->path.col[PA_X], r->path.col[PA_Y], r->path_s, r->path.nrows,
                          r->path_mid, r->path_theta);
    }
    return fmi2OK;
}

static double table_at(const DrvTable *t, int col, double xq, int *hint)
{
    return vs_interp1(t->col[0], t->col[col], t->nrows, xq, hint);
}

/* Half the arc length over which the path's curvature is averaged [m]. */
#define CURVATURE_HALF_WINDOW 1.0

/* Direction of travel: the heading of the last step's displacement (the
 * car's yaw plus its sideslip), the yaw when the car has not moved. */
static double course_angle(VsInstance *c)
{
    double dx = R(x) - M.prev_x, dy = R(y) - M.prev_y;
    if (!M.moved_once || !(dx * dx + dy * dy > 1e-8)) return R(yaw);
    return atan2(dy, dx);
}

/* Road-wheel angle of the preview controller (path_controller preview), from the
 * car's pose predicted prediction_time ahead along its present arc (the
 * yaw rate from the last step's change of yaw): lateral and heading errors
 * there and the path's curvature there. */
static double preview_steering(VsInstance *c, double h, double v)
{
    const ModelResources *r = &c->res;
    const double *px = r->path.col[PA_X], *py = r->path.col[PA_Y];
    int m = r->path.nrows - 1;
    double tau = R(prediction_time), w = CURVATURE_HALF_WINDOW;
    double rate = (M.moved_once && h > 0.0) ? remainder(R(yaw) - M.prev_yaw, 6.283185307179586) / h : 0.0;
    double chi = course_angle(c), turn = rate * tau, lateral, sp, heading, kappa;
    double xp = R(x) + v * tau * cos(chi + 0.5 * turn), yp = R(y) + v * tau * sin(chi + 0.5 * turn);
    DrvPreview p;
    if (M.target_seg < M.path_seg) M.target_seg = M.path_seg;
    sp = drv_path_project(px, py, r->path_s, r->path.nrows, xp, yp, &M.target_seg, &lateral);
    heading = drv_path_heading_at(r->path_mid, r->path_theta, m, sp, &M.heading_seg);
    kappa = (drv_path_heading_at(r->path_mid, r->path_theta, m, sp + w, &M.curvature_seg) -
             drv_path_heading_at(r->path_mid, r->path_theta, m, sp - w, &M.curvature_seg)) /
            (2.0 * w);
    p.look_ahead = R(preview_distance) + R(preview_time) * v;
    p.wheelbase = R(wheelbase);
    p.understeer_gradient = R(understeer_gradient);
    p.speed = v;
    return drv_preview_steering(&p, lateral, remainder(chi + turn - heading, 6.283185307179586),
                                kappa);
}

/* Steering of the path follower, rate limited over the step h. */
static void path_steering(VsInstance *c, double h)
{
    const ModelResources *r = &c->res;
    const double *px = r->path.col[PA_X], *py = r->path.col[PA_Y];
    int n = r->path.nrows;
    double lateral, s0, tx, ty, delta, target, look, v = fabs(R(vx));
    s0 = drv_path_project(px, py, r->path_s, n, R(x), R(y), &M.path_seg, &lateral);
    if (I(path_controller) == PATH_CONTROLLER_PREVIEW) {
        delta = preview_steering(c, h, v);
    } else {
        look = R(preview_distance) + R(preview_time) * v;
        if (M.target_seg < M.path_seg) M.target_seg = M.path_seg;
        drv_path_point(px, py, r->path_s, n, s0 + look, &M.target_seg, &tx, &ty);
        delta = drv_pure_pursuit(R(x), R(y), R(yaw), tx, ty, R(wheelbase));
    }
    if (h > 0.0) M.moved_once = 1;
    M.prev_x = R(x);
    M.prev_y = R(y);
    M.prev_yaw = R(yaw);
    target = vs_clamp(R(steering_ratio) * delta, -R(max_steering_wheel_angle),
                      R(max_steering_wheel_angle));
    /* rate limited from a centred steering wheel at the start */
    M.swa = vs_clamp(target, M.swa - R(max_steering_wheel_rate) * h,
                     M.swa + R(max_steering_wheel_rate) * h);
    R(path_lateral_error) = lateral;
}

/* Outputs at time t; h > 0 is the step just taken (integrators advance),
 * h = 0 at initialisation. */
static void update(VsInstance *c, double t, double h)
{
    const ModelResources *r = &c->res;
    double swa = 0.0, vx_target = 0.0, speed_control = 0.0, brake = 0.0, u = 0.0;
    double umin = B(speed_control_brakes) ? -R(speed_brake_max) : 0.0, umax = R(drive_torque_max);
    double s_front, s_rear;

    M.distance += R(vx) * h;
    if (r->scenario.nrows > 0) {
        swa = table_at(&r->scenario, SC_SWA, t, &M.hint_scenario);
        vx_target = table_at(&r->scenario, SC_VX_TARGET, t, &M.hint_scenario);
        speed_control = table_at(&r->scenario, SC_SPEED_CONTROL, t, &M.hint_scenario);
        brake = table_at(&r->scenario, SC_BRAKE, t, &M.hint_scenario);
    }

    if (speed_control >= 0.5) {
        double e = vx_target - R(vx);
        double integ = M.speed_integral + e * h;
        u = R(speed_kp) * e + R(speed_ki) * integ;
        /* conditional integration: no wind-up while saturated */
        if (!((u > umax && e > 0.0) || (u < umin && e < 0.0))) M.speed_integral = integ;
        u = vs_clamp(R(speed_kp) * e + R(speed_ki) * M.speed_integral, umin, umax);
    }
    R(drive_torque) = u > 0.0 ? u : 0.0;
    R(brake_demand) = brake + (u < 0.0 ? -u : 0.0);
    R(vx_target) = vx_target;

    if (I(steering_mode) == STEERING_MODE_PATH_FOLLOWER) {
        path_steering(c, h);
        R(steering_wheel_angle) = M.swa;
    } else {
        R(steering_wheel_angle) = swa;
        R(path_lateral_error) = 0.0;
    }

    if (B(road_by_time)) {          /* 4-post rig: the road table is played by time */
        s_front = t;
        s_rear = t - R(rig_rear_delay);
    } else {
        s_front = M.distance;
        s_rear = M.distance - R(wheelbase);
    }
    R(distance) = s_front;
    if (r->road.nrows > 0) {
        R(road_height_fl) = table_at(&r->road, RD_HEIGHT_L, s_front, &M.hint_front);
        R(road_height_fr) = table_at(&r->road, RD_HEIGHT_R, s_front, &M.hint_front);
        R(friction_fl) = table_at(&r->road, RD_MU_L, s_front, &M.hint_front);
        R(friction_fr) = table_at(&r->road, RD_MU_R, s_front, &M.hint_front);
        R(road_height_rl) = table_at(&r->road, RD_HEIGHT_L, s_rear, &M.hint_rear);
        R(road_height_rr) = table_at(&r->road, RD_HEIGHT_R, s_rear, &M.hint_rear);
        R(friction_rl) = table_at(&r->road, RD_MU_L, s_rear, &M.hint_rear);
        R(friction_rr) = table_at(&r->road, RD_MU_R, s_rear, &M.hint_rear);
        R(road_bank_angle) = 0.5 * (table_at(&r->road, RD_BANK, s_front, &M.hint_front) +
                                    table_at(&r->road, RD_BANK, s_rear, &M.hint_rear));
    } else {
        R(road_height_fl) = R(road_height_fr) = R(road_height_rl) = R(road_height_rr) = 0.0;
        R(friction_fl) = R(friction_fr) = R(friction_rl) = R(friction_rr) = 1.0;
        R(road_bank_angle) = 0.0;
    }
}

fmi2Status model_initialize(VsInstance *c)
{
    fmi2Status s;   /* the parameter ranges are checked by the generated vs_check_parameters */
    model_release(c);
    s = load_tables(c);
    if (s != fmi2OK) return s;
    if (I(steering_mode) == STEERING_MODE_PATH_FOLLOWER && c->res.path.nrows == 0)
        return vs_error(c, "parameter steering_mode = 1 (path follower) needs path_file "
                           "(or path.csv in the resources folder)");
    memset(&M, 0, sizeof M);
    M.distance = R(initial_distance);
    M.path_seg = -1;
    M.target_seg = -1;
    M.heading_seg = M.curvature_seg = -1;
    update(c, c->st.time, 0.0);
    return fmi2OK;
}

fmi2Status model_do_step(VsInstance *c, fmi2Real h)
{
    update(c, c->st.time + h, h);
    return fmi2OK;
}

void model_release(VsInstance *c)
{
    drv_csv_free(&c->res.scenario);
    drv_csv_free(&c->res.path);
    drv_csv_free(&c->res.road);
    free(c->res.path_s);
    free(c->res.path_mid);
    free(c->res.path_theta);
    c->res.path_s = c->res.path_mid = c->res.path_theta = NULL;
}
