/* Driver: the model's data (see vs_fmu.h for the contract). */
#ifndef DRIVER_MODEL_H
#define DRIVER_MODEL_H

#include "driver_csv.h"

#if defined(__GNUC__)
#pragma GCC visibility push(hidden)
#endif

/* Columns of the three tables, in the order of the *_COLUMNS lists in model.c. */
enum { SC_TIME = 0, SC_SWA, SC_VX_TARGET, SC_SPEED_CONTROL, SC_BRAKE, SC_NCOLS };
enum { PA_X = 0, PA_Y, PA_NCOLS };
enum { RD_DISTANCE = 0, RD_HEIGHT_L, RD_HEIGHT_R, RD_MU_L, RD_MU_R, RD_BANK, RD_NCOLS };
#define RD_NREQUIRED RD_BANK  /* bank_angle is optional (0 when the table has none) */

typedef struct {
    double distance;       /* front axle, m */
    double speed_integral; /* integral of the speed error, m */
    double swa;            /* steering-wheel angle of the path follower, rad */
    int path_seg;          /* path segment of the car's projection */
    int target_seg;        /* path segment of the preview point */
    int heading_seg, curvature_seg; /* path heading interpolation caches */
    double prev_x, prev_y, prev_yaw; /* pose at the last communication point, m, rad */
    int moved_once;        /* a step has been taken (prev_x, prev_y hold a position) */
    int hint_scenario, hint_front, hint_rear; /* interpolation caches */
} ModelState;

typedef struct {
    DrvTable scenario;     /* nrows == 0: no scenario table */
    DrvTable path;         /* nrows == 0: no path */
    DrvTable road;         /* nrows == 0: flat road, friction 1 */
    double *path_s;        /* arc length of each path point */
    double *path_mid;      /* arc length of each segment's midpoint */
    double *path_theta;    /* heading of each segment, unwrapped along the path */
} ModelResources;

#if defined(__GNUC__)
#pragma GCC visibility pop
#endif

#endif
