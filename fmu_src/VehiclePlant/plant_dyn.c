/* plant_dyn.c -- equations of motion of the VehiclePlant; see plant_dyn.h. */
#include <math.h>
#include "plant_dyn.h"

#if defined(__GNUC__)
#pragma GCC visibility push(hidden)
#endif

/* Beyond this |slip| the tyre force is saturated; the deflection states stop
 * growing there, so a sliding tyre recovers quickly when it grips again. */
#define SLIP_CAP 10.0

/* Per-corner quantities of one evaluation. */
typedef struct {
    double df;        /* suspension force less its static preload (spring, bar, stops, damper) */
    double fz;        /* tyre normal force */
    double r_eff;     /* effective rolling radius at the tyre's deflection */
    double fxv, fyv;  /* tyre force in the vehicle frame */
    double fxw, fyw;  /* tyre force in the wheel frame */
    double domega;
} Corner;

/* Relaxation-length tyre slip: sigma du/dt + |Vx| u = slip velocity, with
 * the slip (u / sigma) capped in magnitude. */
static double relax_rate(double slip_velocity, double abs_vx, double slip)
{
    double d = slip_velocity - abs_vx * slip;
    if (slip * d > 0.0 && fabs(slip) > SLIP_CAP) d *= SLIP_CAP / fabs(slip);
    return d;
}

/* Slip velocity [m/s] below which a tyre's contact patch counts as at rest on the road. */
#define REST_SPEED 0.05

/* A wheel that slipped out of a hold sticks again, inside the band, only once its brake can hold
 * it with this margin, unless its spin changed sign in the step (static friction above sliding
 * friction: no stick-slip chatter at the limit). */
#define RESTICK 0.9

/* Weight of the low-speed damping at the wheel's speed over the road |Vx|: 1 at standstill, fading
 * smoothly (half a cosine) to 0 at v_low.  At vanishing speed the relaxation-length model is a
 * spring without damping (the car would rock on its tyres for ever); the damping term in the slip
 * the force is computed from is Pacejka's (2006, 7.2) low-speed correction. */
static double low_speed_weight(const PlantParams *p, double abs_vx)
{
    if (!(p->v_low > 0.0) || abs_vx >= p->v_low) return 0.0;
    return 0.5 * (1.0 + cos(3.141592653589793 * abs_vx / p->v_low));
}

/* Bump and rebound stops: extra stiffness beyond the travel. */
static double stop_force(const PlantParams *p, double s)
{
    if (s > p->travel_c) return p->kbs * (s - p->travel_c);
    if (s < -p->travel_r) return p->kbs * (s + p->travel_r);
    return 0.0;
}

/* Suspension strokes (compression positive) from the body and wheel states. */
static void strokes(const PlantParams *p, const double *x, double *s, double *sd)
{
    int i;
    for (i = 0; i < 4; i++) {
        /* body corner: z - (x_i - x_s) theta + y_i phi  (nose-down pitch lowers the front) */
        double zb = x[X_Z] - p->xsc[i] * x[X_THETA] + p->yc[i] * x[X_PHI];
        double zbd = x[X_W] - p->xsc[i] * x[X_Q] + p->yc[i] * x[X_P];
        s[i] = x[X_ZU + i] - zb;
        sd[i] = x[X_ZUD + i] - zbd;
    }
}

double plant_effective_radius(const PlantParams *p, int i, double defl)
{
    double rho = defl > 0.0 ? defl / p->rho0 : 0.0, r;
    r = p->r0[i] - p->rho0 * (p->reff_d * atan(p->reff_b * rho) + p->reff_f * rho);
    return r > 0.5 * p->r0[i] ? r : 0.5 * p->r0[i];   /* far beyond any real load */
}

/* Normal force from the tyre deflection (lift-off: 0, never pulling), and
 * the effective rolling radius at that deflection. */
static void normal_force(const PlantParams *p, const PlantInputs *u, int i, double tr, const double *x,
                         Corner *k)
{
    double road = u->road0[i] + u->road_rate[i] * tr;
    double defl = p->d0[i] + road - x[X_ZU + i];
    double fz;
    k->r_eff = plant_effective_radius(p, i, defl);
    if (defl <= 0.0) {
        k->fz = 0.0;
        return;
    }
    fz = p->kt * defl + p->ct * (u->road_rate[i] - x[X_ZUD + i]);
    k->fz = fz > 0.0 ? fz : 0.0;
}

/* Tyre forces, slip-state rates and wheel spin acceleration of corner i. */
static void corner_tyre(const PlantParams *p, const PlantInputs *u, int i, const double *x, double *dx,
                        Corner *k, PlantAux *aux)
{
    const double r = x[X_R];
    const int front = i < 2;
    double vxc = x[X_VX] - r * p->yc[i];          /* contact-point velocity, vehicle frame */
    double vyc = x[X_VY] + r * p->xc[i];
    const TyreParams *tyre = &p->tyre[front ? 0 : 1];
    double vxw = vxc, vyw = vyc, avx, kappa, tana, omega, fade, torque, low, rate_x, rate_y;
    if (front) {                                  /* into the steered wheel frame */
        vxw = vxc * u->cos_d + vyc * u->sin_d;
        vyw = -vxc * u->sin_d + vyc * u->cos_d;
    }
    avx = fabs(vxw);
    kappa = x[X_UX + i] / p->sigma_x;
    tana = x[X_UY + i] / p->sigma_y;
    omega = x[X_OMEGA + i];
    /* longitudinal slip velocity omega R_e - Vx, lateral -Vy */
    rate_x = relax_rate(omega * k->r_eff - vxw, avx, kappa);
    rate_y = relax_rate(-vyw, avx, tana);
    low = low_speed_weight(p, avx);
    tyre_forces(tyre, k->fz, u->mu_road[i], kappa + low * p->tau_low_x * rate_x / p->sigma_x,
                tana + low * p->tau_low_y * rate_y / p->sigma_y, &k->fxw, &k->fyw);
    dx[X_UX + i] = rate_x;
    dx[X_UY + i] = rate_y;
    if (front) {
        k->fxv = k->fxw * u->cos_d - k->fyw * u->sin_d;
        k->fyv = k->fxw * u->sin_d + k->fyw * u->cos_d;
    } else {
        k->fxv = k->fxw;
        k->fyv = k->fyw;
    }
    if (u->held[i] == WHEEL_HELD) {
        k->domega = 0.0;    /* stuck: the brake supplies the torque that holds it (plant_step_events) */
    } else {
        /* rolling resistance opposes the spin, fading linearly to zero below omega_reg; the
         * brake is Coulomb friction (its full torque against the spin at the RK4 step's start;
         * at zero spin, against the other torques up to its own: plant_step_events then holds
         * the wheel), or, with the stick off (hold_speed 0), fades as the rolling resistance does */
        fade = omega / u->omega_reg[i];
        fade = fade > 1.0 ? 1.0 : (fade < -1.0 ? -1.0 : fade);
        torque = u->drive[i] - p->f_roll * k->fz * p->rad[i] * fade - p->rad[i] * k->fxw;
        if (!(p->hold_speed > 0.0))
            torque -= u->brake[i] * fade;
        else if (u->brake_dir[i] != 0.0)       /* its direction frozen in the RK4 step */
            torque -= u->brake_dir[i] * u->brake[i];
        else
            torque -= torque > u->brake[i] ? u->brake[i] : (torque < -u->brake[i] ? -u->brake[i] : torque);
        k->domega = torque / p->iw[i];
    }
    dx[X_OMEGA + i] = k->domega;
    if (aux) {   /* the transient slips (the states), without the low-speed damping term */
        aux->low[i] = low;
        aux->slip_velocity_x[i] = omega * k->r_eff - vxw;
        aux->slip_velocity_y[i] = -vyw;
        aux->kappa[i] = kappa;
        aux->tan_alpha[i] = tana;
        aux->fxw[i] = k->fxw;
        aux->fyw[i] = k->fyw;
        aux->r_eff[i] = k->r_eff;
    }
}

/* Suspension force (less preload) of each corner, and the damper current lag. */
static void suspension(const PlantParams *p, const PlantInputs *u, const double *x, double *dx,
                       Corner *k, PlantAux *aux)
{
    double s[4], sd[4];
    int i;
    strokes(p, x, s, sd);
    for (i = 0; i < 4; i++) {
        const int j = i ^ 1;                      /* the other wheel of the axle */
        double arb = p->karb[i >> 1] * (s[i] - s[j]);
        double fd = p->damp_scale * vs_damper_force(&p->damper, x[X_ID + i], sd[i]);
        k[i].df = p->ks[i] * s[i] + arb + stop_force(p, s[i]) + fd;
        dx[X_ID + i] = p->tau_damp > 0.0 ? (u->i_cmd[i] - x[X_ID + i]) / p->tau_damp : 0.0;
        if (aux) {
            aux->stroke[i] = s[i];
            aux->stroke_vel[i] = sd[i];
            aux->f_damp[i] = fd;
        }
    }
}

void plant_eval(const PlantParams *p, const PlantInputs *u, double t, const double *x, double *dx,
                PlantAux *aux)
{
    const double vx = x[X_VX], vy = x[X_VY], r = x[X_R], r2 = r * r;
    const double tr = t - u->t0;
    Corner k[4];
    /* gravity across the road and into it (see plant_dyn.h: road bank) */
    const double g_y = p->g * u->sin_bank, g_n = p->g * u->cos_bank, dg = p->g - g_n;
    double sum_fx, sum_fy = 0.0, mz = 0.0, f_drag, rdot, ax, ay, ay_s, pdot, qdot, wdot;
    double n0, m0, heave = 0.0, lx, ly, jz[4], cpsi, spsi;
    int i;

    suspension(p, u, x, dx, k, aux);
    f_drag = -p->k_drag * vx * fabs(vx);          /* acts at the sprung CoG */
    sum_fx = f_drag;
    for (i = 0; i < 4; i++) {
        normal_force(p, u, i, tr, x, &k[i]);
        corner_tyre(p, u, i, x, dx, &k[i], aux);
        sum_fx += k[i].fxv;
        sum_fy += k[i].fyv;
        mz += p->xc[i] * k[i].fyv - p->yc[i] * k[i].fxv;
    }
    rdot = mz / p->iz;

    /* Longitudinal and pitch, coupled through the sprung CoG moving forward
     * by e_theta * theta:  m ax + ms e_theta qdot = sum Fx,
     * i_theta qdot = n0 - k_ax ax  (moments about the pitch centre; the
     * longitudinal link forces pass through it and give none). */
    n0 = p->ms * g_n * p->e_theta * x[X_THETA] + p->ms * p->e_theta * r2 * p->xs + p->e_theta * f_drag;
    for (i = 0; i < 4; i++) {
        /* lateral link force less its ay part (which cancels left/right) */
        ly = k[i].fyv - p->mu[i] * (rdot * p->xc[i] - r2 * p->yc[i]);
        n0 += -p->xsc[i] * (k[i].df + p->jy[i] * ly)
              + p->mu[i] * p->rad[i] * (rdot * p->yc[i] + r2 * p->xc[i])
              - p->iw[i] * k[i].domega;
    }
    qdot = (n0 - p->k_ax * sum_fx / p->m) / p->den_theta;
    ax = (sum_fx - p->ms * p->e_theta * qdot) / p->m;

    /* Lateral and roll, in the lateral specific force ay_s = ay + g sin(bank):
     * m ay_s - ms e_phi pdot = sum Fy,  i_phi pdot = m0 + k_ay ay_s  (moments
     * about the roll axis). */
    m0 = p->ms * g_n * p->e_phi * x[X_PHI] + p->ms * p->e_phi * rdot * p->xs;
    for (i = 0; i < 4; i++) {
        lx = k[i].fxv - p->mu[i] * (ax - rdot * p->yc[i] - r2 * p->xc[i]);
        ly = k[i].fyv - p->mu[i] * (rdot * p->xc[i] - r2 * p->yc[i]);
        m0 += p->yc[i] * (k[i].df + p->jx[i] * lx) + (p->h_ra - p->hrc[i]) * ly
              + p->mu[i] * p->rad[i] * (rdot * p->xc[i] - r2 * p->yc[i]);
        jz[i] = p->jx[i] * lx;                    /* longitudinal jacking, lateral added below */
    }
    pdot = (m0 + p->k_ay * sum_fy / p->m) / p->den_phi;
    ay_s = (sum_fy + p->ms * p->e_phi * pdot) / p->m;
    ay = ay_s - g_y;

    /* Heave of the sprung mass and vertical motion of the wheels. */
    for (i = 0; i < 4; i++) {
        ly = k[i].fyv - p->mu[i] * (ay_s + rdot * p->xc[i] - r2 * p->yc[i]);
        jz[i] += p->jy[i] * ly;
        heave += k[i].df + jz[i];
        dx[X_ZU + i] = x[X_ZUD + i];
        dx[X_ZUD + i] = ((k[i].fz - p->fz0[i]) - k[i].df - jz[i]) / p->mu[i] + dg;
    }
    wdot = heave / p->ms + dg;

    cpsi = cos(x[X_PSI]);
    spsi = sin(x[X_PSI]);
    dx[X_VX] = ax + r * vy;
    dx[X_VY] = ay - r * vx;
    dx[X_R] = rdot;
    dx[X_PHI] = x[X_P];
    dx[X_P] = pdot;
    dx[X_THETA] = x[X_Q];
    dx[X_Q] = qdot;
    dx[X_Z] = x[X_W];
    dx[X_W] = wdot;
    dx[X_PSI] = r;
    dx[X_XG] = vx * cpsi - vy * spsi;
    dx[X_YG] = vx * spsi + vy * cpsi;

    if (aux) {
        aux->ax = ax;
        aux->ay = ay;
        aux->rdot = rdot;
        aux->pdot = pdot;
        aux->qdot = qdot;
        aux->wdot = wdot;
        for (i = 0; i < 4; i++) {
            aux->zudd[i] = dx[X_ZUD + i];
            aux->fz[i] = k[i].fz;
        }
    }
}

void plant_step_events(const PlantParams *p, PlantInputs *u, double t, double *x, const double *omega_before)
{
    double dx[PX_N], xs[PX_N], dxs[PX_N];
    PlantAux a;
    int i, j, candidate[4], crossed[4], any = 0;
    /* contact patches come to rest at low speed (aux: the rest is only evaluated then) */
    if (p->v_low > 0.0 && fabs(x[X_VX]) < p->v_low + 1.0) {
        plant_eval(p, u, t, x, dx, &a);
        for (i = 0; i < 4; i++) {
            double kappa = x[X_UX + i] / p->sigma_x, tana = x[X_UY + i] / p->sigma_y;
            if (!(a.low[i] > 0.0) || !(hypot(a.slip_velocity_x[i], a.slip_velocity_y[i]) < REST_SPEED)) continue;
            if (tyre_rest_slips(&p->tyre[i < 2 ? 0 : 1], a.fz[i], u->mu_road[i], &kappa, &tana)) {
                x[X_UX + i] = kappa * p->sigma_x;
                x[X_UY + i] = tana * p->sigma_y;
            }
        }
    }
    if (!(p->hold_speed > 0.0)) return;
    for (i = 0; i < 4; i++) {   /* (a wheel without brake torque is WHEEL_FREE: read_inputs) */
        const double w = x[X_OMEGA + i];
        crossed[i] = w * omega_before[i] < 0.0;                 /* its spin changed sign in the step */
        if (u->held[i] == WHEEL_SLIPPED && !(fabs(w) < p->hold_speed)) u->held[i] = WHEEL_FREE;
        /* held; or braked, inside the band or its spin changed sign */
        candidate[i] = u->held[i] == WHEEL_HELD
                       || (u->brake[i] > 0.0 && (fabs(w) < p->hold_speed || crossed[i]));
        any |= candidate[i];
    }
    if (!any) return;
    for (j = 0; j < PX_N; j++) xs[j] = x[j];
    for (i = 0; i < 4; i++)
        if (candidate[i]) xs[X_OMEGA + i] = 0.0;                /* the tyre forces on wheels at rest */
    plant_eval(p, u, t, xs, dxs, &a);
    for (i = 0; i < 4; i++) {
        const double holding = u->drive[i] - p->rad[i] * a.fxw[i];   /* brake torque for domega = 0 at rest */
        if (!candidate[i]) continue;
        if (u->held[i] == WHEEL_HELD) {
            if (fabs(holding) > u->brake[i]) u->held[i] = WHEEL_SLIPPED;   /* the brake cannot hold it */
        } else if (fabs(holding) <= (u->held[i] == WHEEL_SLIPPED && !crossed[i] ? RESTICK : 1.0) * u->brake[i]) {
            u->held[i] = WHEEL_HELD;
            x[X_OMEGA + i] = 0.0;
        }
    }
}

void plant_brake_directions(PlantInputs *u, const double *x)
{
    int i;
    for (i = 0; i < 4; i++) {
        const double w = x[X_OMEGA + i];
        u->brake_dir[i] = w > 0.0 ? 1.0 : (w < 0.0 ? -1.0 : 0.0);
    }
}

void plant_deriv(void *ctx, double t, const double *x, double *dx)
{
    const PlantCtx *c = (const PlantCtx *)ctx;
    plant_eval(c->p, c->u, t, x, dx, (PlantAux *)0);
}

#if defined(__GNUC__)
#pragma GCC visibility pop
#endif
