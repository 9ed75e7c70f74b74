/* Soak: long closed-loop runs of the generated controller, double and float side by side.
 *
 *   soak [--seconds S] [--rate HZ] [--substeps N] [--report-period S] [--disturbance GAIN]
 *
 * Three controllers run in lockstep on one time grid t_k = k Ts:
 *   A  double controller in closed loop with its own double plant (the tree's host/: the
 *      scenario's robot, friction and disturbance);
 *   B  float controller in closed loop with its own double plant;
 *   C  float controller fed A's measurements (a shadow: the same inputs as A, its torque
 *      never applied), so that tau_C - tau_A is the controller's own rounding, with no
 *      closed-loop feedback to correct or amplify it.
 * Every sample: x_d(t) from soak_trajectory (CasADi code of annsym.trajectory: the
 * scenario's trajectory, a line driven back and forth; generated at build time with the
 * sizes and q(0) of soak_config.h), x = h(q, phi_J true), annsym_step, annsym_check_state of
 * every controller, then the plants advance by N RK4 steps with tau held and the scenario's
 * disturbance.
 *
 * Output: CSV on stdout, one row per report period (default 60 s) with the maxima over that
 * period; a controller error (< 0) or a failed annsym_check_state is counted, reported on
 * stderr (first occurrence) and makes the exit status 3. Exit status 2: bad arguments.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "annsym_plant.h"
#include "soak_config.h"
#include "soak_controller.h"
#include "soak_trajectory.h"

#define N SOAK_N /* joints */
#define M SOAK_M /* task-space axes */
#define P SOAK_P /* kinematic parameters */
#define NLOOPS 3 /* A, B, C */
#define TRAJ_W SOAK_TRAJ_SZ_W

/* the plant of the tree is the soak's robot */
typedef char soak_check_plant[(ANNSYM_PLANT_N == N && ANNSYM_PLANT_M == M) ? 1 : -1];

typedef struct {
  double e1_A, e1_B, tau_A, tau_B, de1_AB, dtau_AB, dtau_AC, dphi_AC, trace_W, trace_V, phi_margin;
  long errors[NLOOPS], warnings[NLOOPS], check_failures[NLOOPS];
} period_stats;

static double norm(const double *v, int n) {
  double s = 0;
  int k;
  for (k = 0; k < n; ++k) s += v[k] * v[k];
  return sqrt(s);
}

static double dist(const double *a, const double *b, int n) {
  double s = 0;
  int k;
  for (k = 0; k < n; ++k) s += (a[k] - b[k]) * (a[k] - b[k]);
  return sqrt(s);
}

static double max2(double a, double b) { return a > b ? a : b; }

static double min2(double a, double b) { return a < b ? a : b; }

static int parse_double(const char *text, double *out) {
  char *end;
  *out = strtod(text, &end);
  return (end != text && *end == '\0' && isfinite(*out)) ? 0 : -1;
}

static int trajectory(double t, double xd[M], double xd_dot[M], double xd_ddot[M]) {
  static double w[TRAJ_W];
  static int iw[1];
  const double *arg[1];
  double *res[3];
  arg[0] = &t;
  res[0] = xd;
  res[1] = xd_dot;
  res[2] = xd_ddot;
  return soak_trajectory(arg, res, iw, w, 0);
}

static void pack(double in[SOAK_INPUTS], const double q[N], const double qd[N], const double x[M], const double xd[M],
                 const double xd_dot[M], const double xd_ddot[M]) {
  int k;
  for (k = 0; k < N; ++k) {
    in[k] = q[k];
    in[N + k] = qd[k];
  }
  for (k = 0; k < M; ++k) {
    in[2 * N + k] = x[k];
    in[2 * N + M + k] = xd[k];
    in[2 * N + 2 * M + k] = xd_dot[k];
    in[2 * N + 3 * M + k] = xd_ddot[k];
  }
}

static const char *loop_name[NLOOPS] = {"A (double)", "B (float)", "C (float shadow)"};

static void note(period_stats *st, int loop, int rc, int check, double t, const char *(*msg)(int)) {
  if (rc < 0) {
    if (st->errors[loop]++ == 0) fprintf(stderr, "soak: %s: first error of its period: annsym_step at t = %.6f s: %s\n", loop_name[loop], t, msg(rc));
  } else if (rc > 0) {
    st->warnings[loop]++;
  }
  if (check != 0) {
    if (st->check_failures[loop]++ == 0)
      fprintf(stderr, "soak: %s: first failure of its period: annsym_check_state at t = %.6f s: %s\n", loop_name[loop], t, msg(check));
  }
}

static void bounds(period_stats *st, int (*fn_bounds)(int, double *, double *, double *, double *),
                   int (*fn_phi)(int, double *, double *, double *), int k) {
  double tw, tv, wm, vm, phi[P], lo[P], hi[P];
  int i;
  fn_bounds(k, &tw, &tv, &wm, &vm);
  st->trace_W = max2(st->trace_W, tw / wm);
  st->trace_V = max2(st->trace_V, tv / vm);
  fn_phi(k, phi, lo, hi);
  for (i = 0; i < P; ++i) st->phi_margin = min2(st->phi_margin, min2(phi[i] - lo[i], hi[i] - phi[i]));
}

static void reset(period_stats *st) {
  memset(st, 0, sizeof *st);
  st->phi_margin = INFINITY;
}

int main(int argc, char **argv) {
  double seconds = 3600.0, rate = 4000.0, report = 60.0, gain = 1.0, nsub_d = 3.0, value;
  static const double q0[N] = SOAK_Q0;
  double Ts, h, t, qA[N], qdA[N], qB[N], qdB[N], xA[M], xB[M], xd[M], xd_dot[M], xd_ddot[M];
  double inA[SOAK_INPUTS], inB[SOAK_INPUTS], tauA[N], tauB[N], tauC[N], e1A[M], e1B[M];
  double phiA[P], phiC[P], lo[P], hi[P];
  long n_steps, per_report, step, nsub, k, total_errors = 0, total_checks = 0, total_warnings = 0;
  period_stats st;
  annsym_plant_work wk;
  clock_t started = clock();
  int a, rc, row = 0;

  for (a = 1; a < argc; a += 2) {
    if (a + 1 >= argc || parse_double(argv[a + 1], &value) != 0) {
      fprintf(stderr, "soak: %s needs a finite number\n", argv[a]);
      return 2;
    }
    if (strcmp(argv[a], "--seconds") == 0) seconds = value;
    else if (strcmp(argv[a], "--rate") == 0) rate = value;
    else if (strcmp(argv[a], "--report-period") == 0) report = value;
    else if (strcmp(argv[a], "--substeps") == 0) nsub_d = value;
    else if (strcmp(argv[a], "--disturbance") == 0) gain = value;
    else {
      fprintf(stderr, "soak: unknown option %s\n", argv[a]);
      return 2;
    }
  }
  if (!(seconds > 0) || !(rate > 0) || !(report > 0) || !(nsub_d >= 1)) {
    fprintf(stderr, "soak: need seconds > 0, rate > 0, report period > 0, substeps >= 1\n");
    return 2;
  }
  {
    casadi_int sz_arg, sz_res, sz_iw, sz_w;
    soak_trajectory_work(&sz_arg, &sz_res, &sz_iw, &sz_w);
    if (sz_w > TRAJ_W || sz_iw > 1 || sz_arg > 1 || sz_res > 3) {
      fprintf(stderr, "soak: soak_trajectory needs larger work arrays\n");
      return 2;
    }
  }
  Ts = 1.0 / rate;
  nsub = (long)nsub_d;
  h = Ts / (double)nsub;
  n_steps = (long)floor(seconds * rate + 0.5);
  per_report = (long)floor(report * rate + 0.5);
  if (per_report < 1) per_report = 1;

  rc = soak_double_init(0, Ts);
  if (rc == 0) rc = soak_float_init(0, Ts);
  if (rc == 0) rc = soak_float_init(1, Ts);
  if (rc != 0) {
    fprintf(stderr, "soak: annsym_init: %s\n", soak_double_strerror(rc));
    return 3;
  }
  for (k = 0; k < N; ++k) {
    qA[k] = qB[k] = q0[k]; /* the scenario's q(0), qd(0) = 0 */
    qdA[k] = qdB[k] = 0;
  }

  printf("period,t_end,e1_A_max,e1_B_max,tau_A_max,tau_B_max,de1_AB_max,dtau_AB_max,dtau_AC_max,dphi_AC_end,"
         "trace_W_ratio_max,trace_V_ratio_max,phi_margin_min,errors,warnings,check_failures,wall_s\n");
  reset(&st);
  for (step = 0; step < n_steps; ++step) {
    t = (double)step * Ts;
    trajectory(t, xd, xd_dot, xd_ddot);
    annsym_plant_measure(&wk, qA, xA);
    annsym_plant_measure(&wk, qB, xB);
    pack(inA, qA, qdA, xA, xd, xd_dot, xd_ddot);
    pack(inB, qB, qdB, xB, xd, xd_dot, xd_ddot);

    rc = soak_double_step(0, inA, tauA);
    note(&st, 0, rc, soak_double_check_state(0), t, soak_double_strerror);
    rc = soak_float_step(0, inB, tauB);
    note(&st, 1, rc, soak_float_check_state(0), t, soak_float_strerror);
    rc = soak_float_step(1, inA, tauC);
    note(&st, 2, rc, soak_float_check_state(1), t, soak_float_strerror);

    for (k = 0; k < M; ++k) {
      e1A[k] = xA[k] - xd[k];
      e1B[k] = xB[k] - xd[k];
    }
    st.e1_A = max2(st.e1_A, norm(e1A, M));
    st.e1_B = max2(st.e1_B, norm(e1B, M));
    st.tau_A = max2(st.tau_A, norm(tauA, N));
    st.tau_B = max2(st.tau_B, norm(tauB, N));
    st.de1_AB = max2(st.de1_AB, dist(e1A, e1B, M));
    st.dtau_AB = max2(st.dtau_AB, dist(tauA, tauB, N));
    st.dtau_AC = max2(st.dtau_AC, dist(tauA, tauC, N));
    if (!isfinite(st.e1_A + st.e1_B + st.tau_A + st.tau_B)) {
      fprintf(stderr, "soak: a non-finite signal at t = %.6f s\n", t);
      return 3;
    }

    for (k = 0; k < nsub; ++k) {
      annsym_plant_rk4(&wk, t + (double)k * h, qA, qdA, tauA, gain, h);
      annsym_plant_rk4(&wk, t + (double)k * h, qB, qdB, tauB, gain, h);
    }

    if ((step + 1) % per_report == 0 || step + 1 == n_steps) {
      bounds(&st, soak_double_bounds, soak_double_phi, 0);
      bounds(&st, soak_float_bounds, soak_float_phi, 0);
      bounds(&st, soak_float_bounds, soak_float_phi, 1);
      soak_double_phi(0, phiA, lo, hi);
      soak_float_phi(1, phiC, lo, hi);
      for (k = 0; k < P; ++k) st.dphi_AC = max2(st.dphi_AC, fabs(phiA[k] - phiC[k]));
      printf("%d,%.6f,%.9e,%.9e,%.9e,%.9e,%.9e,%.9e,%.9e,%.9e,%.15f,%.15f,%.9e,%ld,%ld,%ld,%.3f\n", ++row,
             (double)(step + 1) * Ts, st.e1_A, st.e1_B, st.tau_A, st.tau_B, st.de1_AB, st.dtau_AB, st.dtau_AC,
             st.dphi_AC, st.trace_W, st.trace_V, st.phi_margin, st.errors[0] + st.errors[1] + st.errors[2],
             st.warnings[0] + st.warnings[1] + st.warnings[2],
             st.check_failures[0] + st.check_failures[1] + st.check_failures[2],
             (double)(clock() - started) / CLOCKS_PER_SEC);
      fflush(stdout);
      for (k = 0; k < NLOOPS; ++k) {
        total_errors += st.errors[k];
        total_warnings += st.warnings[k];
        total_checks += st.check_failures[k];
      }
      reset(&st);
    }
  }
  fprintf(stderr, "soak: %ld steps of %.9g s (%.6f h simulated) x 3 controllers, %s + %s; errors %ld, warnings %ld, "
          "check_state failures %ld\n", n_steps, Ts, (double)n_steps * Ts / 3600.0, soak_double_precision(),
          soak_float_precision(), total_errors, total_warnings, total_checks);
  return (total_errors == 0 && total_checks == 0) ? 0 : 3;
}
