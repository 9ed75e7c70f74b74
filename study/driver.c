/* The study engine: the generated C controller (annsym.h) in closed loop with the study plant
 * (study_plant.h: the plant of eq. (4) with its uncertain data theta as an input), run over
 * many samples, each reduced to its figures of merit on the fly (no log is written).
 *
 * stdin:  records of STUDY_IN doubles (study_config.h), one per sample:
 *           index, n_rows, per_log, n_sub, Ts [s], gain, settle [s], q0[N], theta[NTHETA],
 *           params[ANNSYM_FW_PARAMS_COUNT] (codegen/embedded/plant.py's params_layout)
 * stdout: records of STUDY_OUT doubles, one per sample, in input order:
 *           index, status (0, or the negative annsym_step code, or -100 for a non-finite
 *           plant state), t_stop [s] (the last row's time),
 *           max |e1_i| over rows with t >= settle [m] (M), sum of |e1|^2 over those rows,
 *           their count, max |tau_j| over all rows [N m] (N), phi_hat at the last row (P),
 *           |e1| at the last row, max Tr(W Gw^-1 W^T), max Tr(V Gv^-1 V^T) over the rows,
 *           1 if phi_hat sat on a bound of its box at a row (else 0),
 *           the number of rows whose torque an actuator limit changed (annsym_sat),
 *           max |e1| (the norm) over the rows with t >= settle [m]
 *
 * The sampled semantics and the log rows are those of annsym.closed_loop (SPEC §7): rows at
 * t = 0, per_log Ts, ..., each holding the state before its sample and the torque the sample
 * produced; t advances by t + Ts, the plant by n_sub RK4 steps of Ts / n_sub from t + k h.
 *
 * On Linux the engine dies with the process that started it (PR_SET_PDEATHSIG, set here rather
 * than between fork and exec in the parent, which is unsafe in a threaded parent): the parent
 * passes its pid in ANNSYM_STUDY_PARENT, and an engine whose parent is already gone exits.
 */
#if defined(__linux__)
#define _POSIX_C_SOURCE 200809L
#include <signal.h>
#include <sys/prctl.h>
#include <unistd.h>
#endif
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "annsym.h"
#include "study_config.h"
#include "study_plant.h"

static double plant_w[STUDY_PLANT_SZ_W + 1];
static int plant_iw[STUDY_PLANT_SZ_IW + 1];
static annsym_real param_values[ANNSYM_FW_PARAMS_COUNT];

static void measure(double t, const double *q, const double *theta, double *x, double *xd, double *xd_dot,
                    double *xd_ddot)
{
    const double *arg[STUDY_PLANT_SZ_ARG];
    double *res[STUDY_PLANT_SZ_RES];
    arg[0] = &t;
    arg[1] = q;
    arg[2] = theta;
    res[0] = x;
    res[1] = xd;
    res[2] = xd_dot;
    res[3] = xd_ddot;
    annsym_study_measure(arg, res, plant_iw, plant_w, 0);
}

static void plant_step(double t, double *q, double *qd, const double *tau, double gain, double h,
                       const double *theta)
{
    const double *arg[STUDY_PLANT_SZ_ARG];
    double *res[STUDY_PLANT_SZ_RES];
    double q_next[ANNSYM_N], qd_next[ANNSYM_N];
    arg[0] = &t;
    arg[1] = q;
    arg[2] = qd;
    arg[3] = tau;
    arg[4] = &gain;
    arg[5] = &h;
    arg[6] = theta;
    res[0] = q_next;
    res[1] = qd_next;
    annsym_study_plant_step(arg, res, plant_iw, plant_w, 0);
    memcpy(q, q_next, sizeof q_next);
    memcpy(qd, qd_next, sizeof qd_next);
}

static void run_sample(const double *in, double *out)
{
    const long n_rows = (long)in[1], per_log = (long)in[2], n_sub = (long)in[3];
    const double Ts = in[4], gain = in[5], settle = in[6];
    const double *q0 = in + 7, *theta = in + 7 + ANNSYM_N, *values = in + 7 + ANNSYM_N + STUDY_NTHETA;
    double *max_e1 = out + 3, *sum_e1sq = out + 3 + ANNSYM_M, *n_late = sum_e1sq + 1;
    double *max_tau = n_late + 1, *phi_last = max_tau + ANNSYM_N, *e1_last = phi_last + ANNSYM_P;
    double *max_trace_W = e1_last + 1, *max_trace_V = max_trace_W + 1, *at_bound = max_trace_V + 1;
    double *saturated_rows = at_bound + 1, *max_e1_norm = saturated_rows + 1;
    static annsym_params p;
    static annsym_state s;
    annsym_input input;
    annsym_real tau[ANNSYM_N];
    double q[ANNSYM_N], qd[ANNSYM_N], x[ANNSYM_M], xd[ANNSYM_M], xd_dot[ANNSYM_M], xd_ddot[ANNSYM_M];
    double t = 0.0;
    const double h = Ts / (double)n_sub;
    long i, j, k;
    int rc;

    memset(out, 0, STUDY_OUT * sizeof out[0]);
    out[0] = in[0];
    for (k = 0; k < ANNSYM_FW_PARAMS_COUNT; ++k) param_values[k] = (annsym_real)values[k];
    annsym_params_default(&p);
    ANNSYM_FW_LOAD_PARAMS(&p, param_values);
    p.Ts = (annsym_real)Ts;
    rc = annsym_init(&s, &p);
    if (rc != ANNSYM_OK) {
        out[1] = (double)rc;
        return;
    }
    for (k = 0; k < ANNSYM_N; ++k) {
        q[k] = q0[k];
        qd[k] = 0.0;
    }
    for (i = 0; i < n_rows; ++i) {
        for (j = 0; j < (i + 1 < n_rows ? per_log : 1); ++j) {
            measure(t, q, theta, x, xd, xd_dot, xd_ddot);
            for (k = 0; k < ANNSYM_M; ++k) {
                input.x[k] = x[k];
                input.xd[k] = xd[k];
                input.xd_dot[k] = xd_dot[k];
                input.xd_ddot[k] = xd_ddot[k];
            }
            for (k = 0; k < ANNSYM_N; ++k) {
                input.q[k] = q[k];
                input.qd[k] = qd[k];
            }
            if (j == 0) { /* a log row: the state before this sample */
                double e1sq = 0.0;
                annsym_real tw, tv;
                const annsym_real *phi = annsym_phi_hat(&s);
                for (k = 0; k < ANNSYM_M; ++k) {
                    const double e = x[k] - xd[k];
                    e1sq += e * e;
                    if (t >= settle - 1e-12 && fabs(e) > max_e1[k]) max_e1[k] = fabs(e);
                }
                if (t >= settle - 1e-12) {
                    *sum_e1sq += e1sq;
                    *n_late += 1.0;
                    if (sqrt(e1sq) > *max_e1_norm) *max_e1_norm = sqrt(e1sq);
                }
                *e1_last = sqrt(e1sq);
                for (k = 0; k < ANNSYM_P; ++k) {
                    phi_last[k] = phi[k];
                    if (phi[k] <= p.phi_lo[k] || phi[k] >= p.phi_hi[k]) *at_bound = 1.0;
                }
                annsym_traces(&s, &p, &tw, &tv);
                if (tw > *max_trace_W) *max_trace_W = tw;
                if (tv > *max_trace_V) *max_trace_V = tv;
                out[2] = t;
            }
            rc = annsym_step(&s, &p, &input, tau);
            if (rc < 0) { /* ANNSYM_WARN_DAMPED (> 0) is a success */
                out[1] = (double)rc;
                return;
            }
            if (j == 0) {
                const annsym_real *sat = annsym_sat(&s);
                int limited = 0;
                for (k = 0; k < ANNSYM_N; ++k) {
                    if (fabs(tau[k]) > max_tau[k]) max_tau[k] = fabs(tau[k]);
                    if (sat[k] != 0) limited = 1;
                }
                *saturated_rows += (double)limited;
            }
            for (k = 0; k < n_sub; ++k) plant_step(t + (double)k * h, q, qd, tau, gain, h, theta);
            for (k = 0; k < ANNSYM_N; ++k) {
                if (!isfinite(q[k]) || !isfinite(qd[k])) {
                    out[1] = -100.0;
                    return;
                }
            }
            t = t + Ts;
        }
    }
}

/* Be killed when the parent ends; exit at once if it has ended already (between the fork and
 * this call the engine may have been adopted by another process). */
static void die_with_parent(void)
{
#if defined(__linux__)
    const char *parent = getenv("ANNSYM_STUDY_PARENT");
    if (prctl(PR_SET_PDEATHSIG, SIGKILL) != 0) return;
    if (parent != NULL && strtol(parent, NULL, 10) != (long)getppid()) exit(1);
#endif
}

int main(void)
{
    static double in[STUDY_IN], out[STUDY_OUT];
    die_with_parent();
    while (fread(in, sizeof in[0], STUDY_IN, stdin) == STUDY_IN) {
        run_sample(in, out);
        if (fwrite(out, sizeof out[0], STUDY_OUT, stdout) != STUDY_OUT) return 1;
        fflush(stdout);
    }
    return ferror(stdin) ? 1 : 0;
}
