/* vs_damper.c -- see vs_damper.h */
#include <math.h>
#include <string.h>
#include "vs_damper.h"

#if defined(__GNUC__)
#pragma GCC visibility push(hidden)
#endif

static int bad(const char **name, double *value, const char *n, double v)
{
    if (name) *name = n;
    if (value) *value = v;
    return 1;
}

double vs_damper_shape(const VsDamperMap *map, double v)
{
    const double r = map->digressivity;
    return v * (r + (1.0 - r) / (1.0 + fabs(v) / map->v_knee));
}

int vs_damper_setup(VsDamperMap *map, const char **bad_name, double *bad_value)
{
    double s;
    if (!(map->current_min >= 0.0)) return bad(bad_name, bad_value, "current_min", map->current_min);
    if (!(map->current_max > map->current_min))
        return bad(bad_name, bad_value, "current_max (must exceed current_min)", map->current_max);
    if (!(map->v_ref > 0.0)) return bad(bad_name, bad_value, "v_ref", map->v_ref);
    if (!(map->v_knee > 0.0)) return bad(bad_name, bad_value, "v_knee", map->v_knee);
    if (!(map->digressivity > 0.0 && map->digressivity <= 1.0))
        return bad(bad_name, bad_value, "digressivity (must lie in (0, 1])", map->digressivity);
    if (!(map->f_soft_rebound > 0.0)) return bad(bad_name, bad_value, "f_soft_rebound", map->f_soft_rebound);
    if (!(map->f_hard_rebound >= map->f_soft_rebound))
        return bad(bad_name, bad_value, "f_hard_rebound (must be >= f_soft_rebound)", map->f_hard_rebound);
    if (!(map->f_soft_compression > 0.0))
        return bad(bad_name, bad_value, "f_soft_compression", map->f_soft_compression);
    if (!(map->f_hard_compression >= map->f_soft_compression))
        return bad(bad_name, bad_value, "f_hard_compression (must be >= f_soft_compression)",
                   map->f_hard_compression);
    s = vs_damper_shape(map, map->v_ref);
    map->c_soft_reb = map->f_soft_rebound / s;
    map->c_hard_reb = map->f_hard_rebound / s;
    map->c_soft_comp = map->f_soft_compression / s;
    map->c_hard_comp = map->f_hard_compression / s;
    return 0;
}

int vs_damper_load(VsDamperMap *map, const double *r, const int vr[9], const char **rule)
{
    /* The fields in the order of damper_map.xml, with the names vs_damper_setup reports. */
    double *const field[9] = {&map->current_min, &map->current_max, &map->v_ref,
                              &map->f_soft_rebound, &map->f_hard_rebound, &map->f_soft_compression,
                              &map->f_hard_compression, &map->v_knee, &map->digressivity};
    static const char *const name[9] = {"current_min", "current_max", "v_ref", "f_soft_rebound",
                                        "f_hard_rebound", "f_soft_compression",
                                        "f_hard_compression", "v_knee", "digressivity"};
    const char *bad = "";
    double value = 0.0;
    int k;
    for (k = 0; k < 9; k++) *field[k] = r[vr[k]];
    if (vs_damper_setup(map, &bad, &value) == 0) return -1;
    for (k = 0; k < 9; k++) {
        size_t n = strlen(name[k]);
        if (strncmp(bad, name[k], n) == 0 && (bad[n] == '\0' || bad[n] == ' ')) {
            *rule = bad[n] == ' ' ? bad + n + 1 : "";
            return k;
        }
    }
    *rule = bad;
    return 0;
}

/* Fraction of the way from soft (0) to hard (1) of current i, clipped. */
static double hardness(const VsDamperMap *map, double i)
{
    double lam = (i - map->current_min) / (map->current_max - map->current_min);
    return lam < 0.0 ? 0.0 : (lam > 1.0 ? 1.0 : lam);
}

void vs_damper_band(const VsDamperMap *map, double v, double *f_soft, double *f_hard)
{
    const double s = vs_damper_shape(map, v);
    if (v > 0.0) {
        *f_soft = s * map->c_soft_comp;
        *f_hard = s * map->c_hard_comp;
    } else {
        *f_soft = s * map->c_soft_reb;
        *f_hard = s * map->c_hard_reb;
    }
}

double vs_damper_force(const VsDamperMap *map, double i, double v)
{
    double fs, fh;
    vs_damper_band(map, v, &fs, &fh);
    return fs + hardness(map, i) * (fh - fs);
}

double vs_damper_current(const VsDamperMap *map, double f_des, double v)
{
    double fs, fh, lam;
    vs_damper_band(map, v, &fs, &fh);
    if (fh == fs) return map->current_min;          /* v = 0 or no range */
    lam = (f_des - fs) / (fh - fs);                 /* same sign logic both ways */
    lam = lam < 0.0 ? 0.0 : (lam > 1.0 ? 1.0 : lam);
    return map->current_min + lam * (map->current_max - map->current_min);
}

#if defined(__GNUC__)
#pragma GCC visibility pop
#endif
