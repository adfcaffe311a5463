/*
 * vs_damper.h -- the semi-active (continuously variable) damper map, shared
 * by the VehiclePlant (force from current) and the SkyhookController
 * (current from a desired force): both use these pure functions over the
 * same parameter struct, so the controller inverts exactly the plant's map.
 *
 * Conventions: stroke velocity v > 0 in compression (bump), v < 0 in rebound;
 * the damper force has the sign of v (compression positive: it pushes the
 * body up and the wheel down while the damper is being compressed).
 *
 * Map: the force is an interpolation between a soft and a hard curve,
 *     F(i, v) = shape(v) * [c_soft + lambda(i) * (c_hard - c_soft)],
 *     lambda(i) = (i - current_min) / (current_max - current_min) in [0, 1],
 * with the coefficients c taken for rebound or compression by the sign of v.
 * The shape is digressive: slope 1 at small |v|, slope `digressivity` at
 * large |v|, with the knee at v_knee:
 *     shape(v) = v * (r + (1 - r) / (1 + |v| / v_knee)),  r = digressivity.
 * Each coefficient is set so the curve gives the stated force at v_ref:
 *     c = F_ref / shape(v_ref).
 * Currents outside [current_min, current_max] are clipped (the valve's
 * range); current_min is the softest setting.
 */
#ifndef VS_DAMPER_H
#define VS_DAMPER_H

#if defined(__GNUC__)
#pragma GCC visibility push(hidden)
#endif

typedef struct {
    /* parameters (set these, then call vs_damper_setup) */
    double current_min;          /* A, softest valve current */
    double current_max;          /* A, hardest valve current */
    double v_ref;                /* m/s, stroke speed at which the forces below are given */
    double f_soft_rebound;       /* N, magnitude at -v_ref and current_min */
    double f_hard_rebound;       /* N, magnitude at -v_ref and current_max */
    double f_soft_compression;   /* N, at +v_ref and current_min */
    double f_hard_compression;   /* N, at +v_ref and current_max */
    double v_knee;               /* m/s, knee of the digressive curve */
    double digressivity;         /* 1, high-speed slope / low-speed slope, in (0, 1] */
    /* derived by vs_damper_setup (N s/m, per unit of shape) */
    double c_soft_reb, c_hard_reb, c_soft_comp, c_hard_comp;
} VsDamperMap;

/* Checks the parameters and derives the coefficients.  Returns 0 when the
 * map is valid; otherwise 1 with *bad_name set to the name of the offending
 * field and *bad_value to its value (the map is then unusable). */
int vs_damper_setup(VsDamperMap *map, const char **bad_name, double *bad_value);

/* The one copy of the map's parameters from the model's variables: r[vr[k]]
 * for the k-th parameter of modelDescription/damper_map.xml (pass the
 * generated VS_GROUP_DAMPER_MAP as vr: its order is the order of the fields
 * above), then vs_damper_setup.  Returns -1 when the map is valid; otherwise
 * the index k of the offending parameter, with *rule saying what it breaks. */
int vs_damper_load(VsDamperMap *map, const double *r, const int vr[9], const char **rule);

/* The digressive shape function (m/s). */
double vs_damper_shape(const VsDamperMap *map, double v);

/* Damper force (N, sign of v) at valve current i (A) and stroke velocity v. */
double vs_damper_force(const VsDamperMap *map, double i, double v);

/* The softest and hardest force the damper can give at stroke velocity v
 * (both with the sign of v; equal to 0 at v = 0). */
void vs_damper_band(const VsDamperMap *map, double v, double *f_soft, double *f_hard);

/* Inverse map: the current (A) that gives the desired force f_des at stroke
 * velocity v, clipped to [current_min, current_max].  A force outside the
 * band the damper can give at v is clipped to the band: a demand of the
 * wrong sign (active force) or below the soft curve gives current_min, one
 * above the hard curve current_max.  At v = 0 the force does not depend on
 * the current; current_min is returned.  vs_damper_force(map,
 * vs_damper_current(map, f, v), v) == f for any f inside the band. */
double vs_damper_current(const VsDamperMap *map, double f_des, double v);

#if defined(__GNUC__)
#pragma GCC visibility pop
#endif

#endif /* VS_DAMPER_H */
