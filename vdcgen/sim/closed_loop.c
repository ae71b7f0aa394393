/* The closed loop of vdcgen.sim.loop, sample by sample, in C: one call from Python per chunk.
 *
 * It does what the Python loop (vdcgen/sim/loop.py: `_python_samples`) does per sample k, in the
 * same order and with the same floating-point operations, so that every recorded series is the
 * same to the last bit (tests/sim/test_compiled_loop.py):
 *
 *   u_out = the delay queue's head (0 without a delay);  plant_outputs(y, u_out)
 *   sensors   q_m = Δ·rint(q/Δ) (the encoders' steps, none where Δ <= 0), dq_m = dq,
 *             pa_m, pb_m = clip(p (lagged) + noise[k], 0, full scale)            (plant/sensors.py)
 *   reference χ_d, χ̇_d, χ̈_d, f_d of sample k (sampled before the run), f_m = −F_env on the task axes
 *   control   <spec>_controller_step, the generated C, through its CasADi entry point
 *   delay     u_k enters the queue, u_{k−d} leaves it (the command applied over [t_k, t_k+1))
 *   record    row k of every series;  state ← state_next;  stop at a non-finite y or u
 *   plant     plant_sample(y, u_{k−d}) → y_{k+1}  (its RK4 substeps and projection, generated C)
 *
 * The CasADi functions are called through pointers to the harness's own buffers (arg, res, iw, w,
 * mem of vdcgen.harness.CFunction), so the controller and the plant are the very libraries the
 * Python loop calls. Nothing here allocates; the caller owns every array.
 * Compiled with -ffp-contract=off (vdcgen.sim.compiled_loop): a fused multiply-add would round the
 * lag's update differently from numpy's two operations.
 * The fault injection of a scenario (vdcgen.sim.injection, Python) acts between the sensors and
 * the step: the caller runs such a sample as `vdc_loop_sense` then `vdc_loop_run(.., sensed=1)`.
 */
#include <math.h>
#include <stddef.h>
#include <string.h>

typedef long long vdc_int;
typedef int (*vdc_casadi_fn)(const double **arg, double **res, vdc_int *iw, double *w, int mem);

typedef struct {               /* one CasADi function with the harness's buffers */
    vdc_casadi_fn f;
    const double **arg;
    double **res;
    vdc_int *iw;
    double *w;
    vdc_int mem;
} vdc_call;

typedef struct {
    /* sizes: plant joints, controlled joints, task axes, hydraulic actuators, plant state,
       V's nonzeros, adapted masses, force rows, controller state, delay [samples], last sample N */
    vdc_int n, nc, m, nh, ny, nv, n_mass, n_force, n_state, delay, N;
    vdc_call outputs, step, sample;
    /* the plant's buffers: its state (plant_sample's input and result, plant_outputs' input) and
       commands, plant_outputs' results */
    double *y, *y_next, *o_y, *u_out, *u_sample, *o_p, *o_v, *o_F, *o_R, *o_effort;
    /* the step's input buffers (a_pa, a_pb NULL without hydraulic actuators) */
    double *a_state, *a_chi_d, *a_dchi_d, *a_ddchi_d, *a_f_d, *a_q, *a_dq, *a_pa, *a_pb, *a_f;
    /* its output buffers (r_fpr NULL without hydraulic actuators) */
    const double *r_u, *r_state_next, *r_gf, *r_fault, *r_status, *r_fpr;
    /* sensors: controlled joints (nc), encoder steps (nc), pressure indices into y (nh each),
       noise (N + 1, nh, 2), full scale, the transmitters' lag (a, c, its (2, nh) state and last
       input, and this sample's (2, nh) pressures) */
    const vdc_int *ctrl, *i_a, *i_b;
    const double *enc_step;
    const double *noise;
    double p_full_scale;
    vdc_int lag_on, lag_started;
    double lag_a, lag_c;
    double *lag_y, *lag_p, *lag_in;
    /* the ideal force sensor: f_m[force_i] = −F_env[force_j] */
    const vdc_int *force_i, *force_j;
    /* the reference series, (N + 1, m) each */
    const double *s_chi_d, *s_dchi_d, *s_ddchi_d, *s_f_d;
    /* the delay queue: `delay` commands of n, its head */
    double *queue;
    vdc_int head;
    /* scratch: u of this sample (n) */
    double *u;
    /* the record, row k of each: (N+1, ny), (N+1, 3), (N+1, nv), ... */
    double *rec_y, *rec_p, *rec_v, *rec_F, *rec_R, *rec_effort, *rec_u, *rec_ua, *rec_gf, *rec_mass,
        *rec_fault, *rec_status, *rec_fpr, *rec_q, *rec_dq, *rec_pa, *rec_pb, *rec_f;
    const vdc_int *i_mass;
    /* out: the sample at which the run stopped on a non-finite value, else −1; the call that
       returned a nonzero flag (1 plant_outputs, 2 the step, 3 plant_sample) and its sample */
    vdc_int stopped_at, failed_call, failed_at;
} vdc_loop;

/* the entry points, called from Python through ctypes (vdcgen.sim.compiled_loop) */
vdc_int vdc_loop_size(void);
vdc_int vdc_loop_fields(void);
const char *vdc_loop_field(vdc_int i, vdc_int *offset);
int vdc_loop_sense(vdc_loop *L, vdc_int k);
int vdc_loop_run(vdc_loop *L, vdc_int k0, vdc_int k1, vdc_int sensed);

/* every field's name and offset, for the ctypes mirror's check (vdcgen.sim.compiled_loop) */
#define VDC_FIELD(name) {#name, offsetof(vdc_loop, name)}
static const struct { const char *name; size_t offset; } vdc_fields[] = {
    VDC_FIELD(n), VDC_FIELD(nc), VDC_FIELD(m), VDC_FIELD(nh), VDC_FIELD(ny), VDC_FIELD(nv), VDC_FIELD(n_mass),
    VDC_FIELD(n_force), VDC_FIELD(n_state), VDC_FIELD(delay), VDC_FIELD(N), VDC_FIELD(outputs), VDC_FIELD(step),
    VDC_FIELD(sample), VDC_FIELD(y), VDC_FIELD(y_next), VDC_FIELD(o_y), VDC_FIELD(u_out), VDC_FIELD(u_sample),
    VDC_FIELD(o_p), VDC_FIELD(o_v), VDC_FIELD(o_F), VDC_FIELD(o_R), VDC_FIELD(o_effort), VDC_FIELD(a_state),
    VDC_FIELD(a_chi_d), VDC_FIELD(a_dchi_d), VDC_FIELD(a_ddchi_d), VDC_FIELD(a_f_d), VDC_FIELD(a_q), VDC_FIELD(a_dq),
    VDC_FIELD(a_pa), VDC_FIELD(a_pb), VDC_FIELD(a_f), VDC_FIELD(r_u), VDC_FIELD(r_state_next), VDC_FIELD(r_gf),
    VDC_FIELD(r_fault), VDC_FIELD(r_status), VDC_FIELD(r_fpr), VDC_FIELD(ctrl), VDC_FIELD(i_a), VDC_FIELD(i_b),
    VDC_FIELD(enc_step), VDC_FIELD(noise), VDC_FIELD(p_full_scale), VDC_FIELD(lag_on), VDC_FIELD(lag_started),
    VDC_FIELD(lag_a), VDC_FIELD(lag_c), VDC_FIELD(lag_y), VDC_FIELD(lag_p), VDC_FIELD(lag_in), VDC_FIELD(force_i),
    VDC_FIELD(force_j), VDC_FIELD(s_chi_d), VDC_FIELD(s_dchi_d), VDC_FIELD(s_ddchi_d), VDC_FIELD(s_f_d), VDC_FIELD(queue),
    VDC_FIELD(head), VDC_FIELD(u), VDC_FIELD(rec_y), VDC_FIELD(rec_p), VDC_FIELD(rec_v), VDC_FIELD(rec_F),
    VDC_FIELD(rec_R), VDC_FIELD(rec_effort), VDC_FIELD(rec_u), VDC_FIELD(rec_ua), VDC_FIELD(rec_gf),
    VDC_FIELD(rec_mass), VDC_FIELD(rec_fault), VDC_FIELD(rec_status), VDC_FIELD(rec_fpr), VDC_FIELD(rec_q),
    VDC_FIELD(rec_dq), VDC_FIELD(rec_pa), VDC_FIELD(rec_pb), VDC_FIELD(rec_f), VDC_FIELD(i_mass),
    VDC_FIELD(stopped_at), VDC_FIELD(failed_call), VDC_FIELD(failed_at)};

vdc_int vdc_loop_size(void) { return (vdc_int) sizeof(vdc_loop); }

vdc_int vdc_loop_fields(void)
{
    const size_t count = sizeof vdc_fields / sizeof vdc_fields[0];
    return (vdc_int) count;
}

/* the name of field i, its offset in *offset */
const char *vdc_loop_field(vdc_int i, vdc_int *offset)
{
    *offset = (vdc_int) vdc_fields[i].offset;
    return vdc_fields[i].name;
}

static void copy(double *dst, const double *src, vdc_int count)
{
    if (count > 0) {
        (void) memcpy(dst, src, (size_t) count * sizeof(double));
    }
}

/* one generated function on its buffers; a nonzero flag is kept with the call and the sample */
static int call(vdc_loop *L, const vdc_call *c, vdc_int which, vdc_int k)
{
    int flag = c->f(c->arg, c->res, c->iw, c->w, (int) c->mem);
    if (flag != 0) {
        L->failed_call = which;
        L->failed_at = k;
    }
    return flag;
}

/* plant_outputs(y, u_out), on the plant's state of sample k */
static int outputs(vdc_loop *L, vdc_int k)
{
    copy(L->o_y, L->y, L->ny);
    return call(L, &L->outputs, 1, k);
}

/* plant/sensors.py: noisy_pressure_reading, np.add(p, noise).clip(0, full scale) */
static double pressure(double p, double noise, double full_scale)
{
    double v = p + noise;
    return v < 0.0 ? 0.0 : (v > full_scale ? full_scale : v);
}

/* plant/sensors.py: pressure_lag, on the (2, nh) pressures p; out is the lag's state */
static void lag(vdc_loop *L, const double *p)
{
    vdc_int i, size = 2 * L->nh;
    double k_prev = 1.0 - L->lag_a - L->lag_c;
    if (L->lag_started == 0) {
        copy(L->lag_y, p, size);
        copy(L->lag_p, p, size);
        L->lag_started = 1;
        return;
    }
    for (i = 0; i < size; ++i) {
        L->lag_y[i] *= L->lag_a;
        L->lag_y[i] += k_prev * L->lag_p[i] + L->lag_c * p[i];
        L->lag_p[i] = p[i];
    }
}

/* The head of the queue (or 0), the plant's outputs, the sensors and the reference of sample k. */
int vdc_loop_sense(vdc_loop *L, vdc_int k)
{
    vdc_int i, n = L->n, nc = L->nc, nh = L->nh, m = L->m;
    const double *q = L->y, *dq = L->y + n;
    int flag;
    if (L->delay > 0) {
        copy(L->u_out, L->queue + L->head * n, n);
    } else {
        for (i = 0; i < n; ++i) {
            L->u_out[i] = 0.0;
        }
    }
    flag = outputs(L, k);
    if (flag != 0) {
        return flag;
    }
    for (i = 0; i < nc; ++i) {                                         /* the encoders */
        double s = L->enc_step[i], v = q[L->ctrl[i]];
        L->a_q[i] = s > 0.0 ? s * rint(v / s) : v;
        L->a_dq[i] = dq[L->ctrl[i]];
    }
    if (nh > 0) {                                                      /* the transmitters */
        const double *noise = L->noise + k * nh * 2;
        const double *read;                /* the (2, nh) pressures of this sample, through the lag */
        for (i = 0; i < nh; ++i) {
            L->lag_in[i] = L->y[L->i_a[i]];
            L->lag_in[nh + i] = L->y[L->i_b[i]];
        }
        if (L->lag_on != 0) {
            lag(L, L->lag_in);
        }
        read = (L->lag_on != 0) ? L->lag_y : L->lag_in;
        for (i = 0; i < nh; ++i) {
            L->a_pa[i] = pressure(read[i], noise[2 * i], L->p_full_scale);
            L->a_pb[i] = pressure(read[nh + i], noise[2 * i + 1], L->p_full_scale);
        }
    }
    copy(L->a_chi_d, L->s_chi_d + k * m, m);
    copy(L->a_dchi_d, L->s_dchi_d + k * m, m);
    copy(L->a_ddchi_d, L->s_ddchi_d + k * m, m);
    copy(L->a_f_d, L->s_f_d + k * m, m);
    for (i = 0; i < L->n_force; ++i) {
        L->a_f[L->force_i[i]] = -L->o_F[L->force_j[i]];
    }
    return 0;
}

/* Samples k0 … k1 − 1 (the last one N is not advanced); `sensed`: sample k0's sensors were read
   (vdc_loop_sense) and maybe overwritten by an injection. 0, or the flag of a failed call; a
   non-finite y or u stops the run at that sample (stopped_at). */
int vdc_loop_run(vdc_loop *L, vdc_int k0, vdc_int k1, vdc_int sensed)
{
    vdc_int k, i, n = L->n, nc = L->nc, nh = L->nh, m = L->m;
    L->stopped_at = -1;
    L->failed_call = -1;
    L->failed_at = -1;
    for (k = k0; k < k1; ++k) {
        double *ua;
        int finite = 1, flag;
        if (sensed == 0 || k != k0) {
            flag = vdc_loop_sense(L, k);
            if (flag != 0) {
                return flag;
            }
        }
        flag = call(L, &L->step, 2, k);
        if (flag != 0) {
            return flag;
        }
        for (i = 0; i < n; ++i) {
            L->u[i] = 0.0;
        }
        for (i = 0; i < nc; ++i) {
            L->u[L->ctrl[i]] = L->r_u[i];
        }
        ua = L->u_sample;                          /* u_act, the command applied over this period */
        if (L->delay > 0) {                        /* u_act = the queue's head; u takes its place */
            copy(ua, L->queue + L->head * n, n);
            copy(L->queue + L->head * n, L->u, n);
            L->head = (L->head + 1) % L->delay;
        } else {
            copy(ua, L->u, n);
            copy(L->u_out, ua, n);
            flag = outputs(L, k);
            if (flag != 0) {
                return flag;
            }
        }
        copy(L->rec_y + k * L->ny, L->y, L->ny);
        copy(L->rec_p + k * 3, L->o_p, 3);
        copy(L->rec_v + k * L->nv, L->o_v, L->nv);
        copy(L->rec_F + k * 3, L->o_F, 3);
        copy(L->rec_R + k * 9, L->o_R, 9);
        copy(L->rec_effort + k * n, L->o_effort, n);
        copy(L->rec_u + k * n, L->u, n);
        copy(L->rec_ua + k * n, ua, n);
        copy(L->rec_gf + k * m, L->r_gf, m);
        for (i = 0; i < L->n_mass; ++i) {
            L->rec_mass[k * L->n_mass + i] = L->r_state_next[L->i_mass[i]];
        }
        L->rec_fault[k] = L->r_fault[0];
        L->rec_status[k] = L->r_status[0];
        copy(L->rec_q + k * nc, L->a_q, nc);
        copy(L->rec_dq + k * nc, L->a_dq, nc);
        if (nh > 0) {
            copy(L->rec_pa + k * nh, L->a_pa, nh);
            copy(L->rec_pb + k * nh, L->a_pb, nh);
            copy(L->rec_fpr + k * nh, L->r_fpr, nh);
        }
        copy(L->rec_f + k * m, L->a_f, m);
        copy(L->a_state, L->r_state_next, L->n_state);
        for (i = 0; i < L->ny; ++i) {
            if (isfinite(L->y[i]) == 0) {
                finite = 0;
            }
        }
        for (i = 0; i < n; ++i) {
            if (isfinite(L->u[i]) == 0) {
                finite = 0;
            }
        }
        if (finite == 0) {
            L->stopped_at = k;
            return 0;
        }
        if (k == L->N) {
            return 0;
        }
        flag = call(L, &L->sample, 3, k);
        if (flag != 0) {
            return flag;
        }
        copy(L->y, L->y_next, L->ny);
    }
    return 0;
}
