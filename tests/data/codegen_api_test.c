/* Error paths and isolation of the generated annsym C API (driven by
 * tests/integration/test_codegen_api.py, compiled against each build directory).
 * Prints one line per check ("ok NAME" / "FAIL NAME: why") and "sizeof_state N" /
 * "sizeof_params N"; exit status = number of failed checks. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "annsym.h"

#define NW (ANNSYM_N * (ANNSYM_NH + 1))
#define NV (ANNSYM_NH * ANNSYM_NZ)

static int failures = 0;

static void check(int ok, const char *name, const char *why) {
  if (ok) {
    printf("ok %s\n", name);
  } else {
    printf("FAIL %s: %s\n", name, why);
    ++failures;
  }
}

static void expect(int got, int want, const char *name) {
  char why[160];
  snprintf(why, sizeof why, "got %d (%s), want %d (%s)", got, annsym_strerror(got), want, annsym_strerror(want));
  check(got == want, name, why);
}

static void sample_input(annsym_input *in, double t) {
  int k;
  for (k = 0; k < ANNSYM_N; ++k) {
    in->q[k] = (annsym_real)(0.1 * (k + 1) + 0.01 * t);
    in->qd[k] = (annsym_real)(0.05 * (k + 1) - 0.02 * t);
  }
  for (k = 0; k < ANNSYM_M; ++k) {
    in->x[k] = (annsym_real)(0.4 + 0.01 * k);
    in->xd[k] = (annsym_real)(0.41 - 0.01 * k + 0.01 * t);
    in->xd_dot[k] = (annsym_real)(0.01 * (k + 1));
    in->xd_ddot[k] = 0;
  }
}

static annsym_real *input_field(annsym_input *in, int which) {
  switch (which) {
    case 0: return in->q;
    case 1: return in->qd;
    case 2: return in->x;
    case 3: return in->xd;
    case 4: return in->xd_dot;
    default: return in->xd_ddot;
  }
}

static void test_params(void) {
  annsym_params p, bad;
  annsym_state s;
  annsym_params_default(&p);
  expect(annsym_check_params(&p), ANNSYM_OK, "defaults_valid");
  check(fabs((double)p.Ts * ANNSYM_DEFAULT_SAMPLE_RATE - 1.0) < 1e-6, "default_Ts", "Ts != 1/rate");
  check(p.W0 == NULL && p.V0 == NULL, "default_zero_weights", "W0/V0 not NULL");
  expect(annsym_init(&s, &p), ANNSYM_OK, "init_defaults");
  bad = p; bad.K1[0] = 0; expect(annsym_init(&s, &bad), ANNSYM_ERR_GAIN, "reject_K1_zero");
  bad = p; bad.K2[1] = -1; expect(annsym_init(&s, &bad), ANNSYM_ERR_GAIN, "reject_K2_negative");
  bad = p; bad.gamma_beta[3] = (annsym_real)INFINITY; expect(annsym_init(&s, &bad), ANNSYM_ERR_GAIN, "reject_gamma_beta_inf");
  bad = p; bad.gamma_w[5] = (annsym_real)NAN; expect(annsym_init(&s, &bad), ANNSYM_ERR_GAIN, "reject_gamma_w_nan");
  bad = p; bad.gamma_v[ANNSYM_NZ - 1] = 0; expect(annsym_init(&s, &bad), ANNSYM_ERR_GAIN, "reject_gamma_v_zero");
  bad = p; bad.W_m = 0; expect(annsym_init(&s, &bad), ANNSYM_ERR_PARAM, "reject_W_m_zero");
  bad = p; bad.V_m = -5; expect(annsym_init(&s, &bad), ANNSYM_ERR_PARAM, "reject_V_m_negative");
  bad = p; bad.delta_M = (annsym_real)NAN; expect(annsym_init(&s, &bad), ANNSYM_ERR_PARAM, "reject_delta_M_nan");
  bad = p; bad.epsilon = (annsym_real)INFINITY; expect(annsym_init(&s, &bad), ANNSYM_ERR_PARAM, "reject_epsilon_inf");
  bad = p; bad.k_u = 0; expect(annsym_init(&s, &bad), ANNSYM_ERR_PARAM, "reject_k_u_zero");
  bad = p; bad.lambda[2] = (annsym_real)NAN; expect(annsym_init(&s, &bad), ANNSYM_ERR_PARAM, "reject_lambda_nan");
  bad = p; bad.phi_lo[1] = bad.phi_hi[1] + 1; expect(annsym_init(&s, &bad), ANNSYM_ERR_PARAM, "reject_phi_box_empty");
  bad = p; bad.Ts = 0; expect(annsym_init(&s, &bad), ANNSYM_ERR_SAMPLE_PERIOD, "reject_Ts_zero");
  bad = p; bad.Ts = (annsym_real)NAN; expect(annsym_init(&s, &bad), ANNSYM_ERR_SAMPLE_PERIOD, "reject_Ts_nan");
  bad = p; bad.phi0[0] = bad.phi_hi[0] + (annsym_real)0.01; expect(annsym_init(&s, &bad), ANNSYM_ERR_PHI0, "reject_phi0_above");
  bad = p; bad.phi0[3] = (annsym_real)NAN; expect(annsym_init(&s, &bad), ANNSYM_ERR_PHI0, "reject_phi0_nan");
  expect(annsym_init(NULL, &p), ANNSYM_ERR_NULL, "init_null_state");
  expect(annsym_init(&s, NULL), ANNSYM_ERR_NULL, "init_null_params");
  expect(annsym_check_params(NULL), ANNSYM_ERR_NULL, "check_params_null");
}

static void test_initial_weights(void) {
  static annsym_real W0[NW], V0[NV];
  annsym_params p;
  annsym_state s;
  int k, same = 1;
  annsym_params_default(&p);
  /* Tr(W0 Gw^-1 W0^T) = NW * c^2 / gamma: just above W_m */
  for (k = 0; k < NW; ++k) W0[k] = (annsym_real)sqrt(1.01 * (double)p.W_m * (double)p.gamma_w[0] / NW);
  p.W0 = W0;
  expect(annsym_init(&s, &p), ANNSYM_ERR_W0, "reject_W0_trace");
  for (k = 0; k < NW; ++k) W0[k] = (annsym_real)sqrt(0.5 * (double)p.W_m * (double)p.gamma_w[0] / NW);
  W0[7] = (annsym_real)NAN;
  expect(annsym_init(&s, &p), ANNSYM_ERR_W0, "reject_W0_nan");
  W0[7] = 0;
  expect(annsym_init(&s, &p), ANNSYM_OK, "accept_W0_inside");
  for (k = 0; k < NV; ++k) V0[k] = (annsym_real)sqrt(1.01 * (double)p.V_m * (double)p.gamma_v[0] / NV);
  p.V0 = V0;
  expect(annsym_init(&s, &p), ANNSYM_ERR_V0, "reject_V0_trace");
  for (k = 0; k < NV; ++k) V0[k] = (annsym_real)(0.01 * ((k % 7) - 3));
  expect(annsym_init(&s, &p), ANNSYM_OK, "accept_V0_inside");
  for (k = 0; k < NV; ++k) same = same && annsym_V(&s)[k] == V0[k];
  for (k = 0; k < NW; ++k) same = same && annsym_W(&s)[k] == W0[k];
  check(same, "init_copies_weights", "state differs from W0/V0");
  expect(annsym_check_state(&s, &p), ANNSYM_OK, "check_state_after_init");
}

static void test_step_errors(void) {
  static annsym_state s, before;
  annsym_params p;
  annsym_input in, bad;
  annsym_real tau[ANNSYM_N];
  int which, k, rc;
  annsym_params_default(&p);
  annsym_init(&s, &p);
  sample_input(&in, 0);
  expect(annsym_step(&s, &p, &in, tau), ANNSYM_OK, "step_ok");
  for (which = 0; which < 6; ++which) {
    for (k = 0; k < 2; ++k) {
      char name[64];
      int untouched, safe = 1, j;
      bad = in;
      input_field(&bad, which)[k % ANNSYM_N] = k == 0 ? (annsym_real)NAN : (annsym_real)-INFINITY;
      memcpy(&before, &s, sizeof s);
      for (j = 0; j < ANNSYM_N; ++j) tau[j] = 12345;
      rc = annsym_step(&s, &p, &bad, tau);
      snprintf(name, sizeof name, "nonfinite_input_%d_%d", which, k);
      expect(rc, ANNSYM_ERR_INPUT, name);
      untouched = memcmp(&before, &s, sizeof s) == 0;
      snprintf(name, sizeof name, "state_untouched_%d_%d", which, k);
      check(untouched, name, "state changed");
      for (j = 0; j < ANNSYM_N; ++j) {
        annsym_real want = isfinite(bad.qd[j]) ? -p.K2[j] * bad.qd[j] : 0;
        safe = safe && tau[j] == want;
      }
      snprintf(name, sizeof name, "safe_torque_%d_%d", which, k);
      check(safe, name, "tau is not -K2 qd (0 where qd is not finite)");
    }
  }
  expect(annsym_step(NULL, &p, &in, tau), ANNSYM_ERR_NULL, "step_null_state");
  expect(annsym_step(&s, &p, &in, NULL), ANNSYM_ERR_NULL, "step_null_tau");
  memcpy(&before, &s, sizeof s);
  before.magic = 0;
  expect(annsym_step(&before, &p, &in, tau), ANNSYM_ERR_UNINIT, "step_uninitialised");
  expect(annsym_check_state(&before, &p), ANNSYM_ERR_UNINIT, "check_state_uninitialised");
}

static void test_numeric_error(void) {
  /* phi_hat = 0 is inside the box [0, 0.5]^4 and makes the estimated Jacobian zero:
   * the solve of (15) is singular and the step must be rejected without committing. */
  static annsym_state s, before;
  annsym_params p;
  annsym_input in;
  annsym_real tau[ANNSYM_N];
  int k, safe = 1, same;
  annsym_params_default(&p);
  for (k = 0; k < ANNSYM_P; ++k) p.phi0[k] = 0;
  expect(annsym_init(&s, &p), ANNSYM_OK, "init_singular_estimate");
  sample_input(&in, 0);
  memcpy(&before, &s, sizeof s);
  expect(annsym_step(&s, &p, &in, tau), ANNSYM_ERR_NUMERIC, "numeric_error");
  same = s.cur == before.cur && memcmp(&s.buf[s.cur], &before.buf[before.cur], sizeof s.buf[0]) == 0;
  check(same, "numeric_error_state_kept", "current state changed");
  for (k = 0; k < ANNSYM_N; ++k) safe = safe && tau[k] == -p.K2[k] * in.qd[k];
  check(safe, "numeric_error_safe_torque", "tau is not -K2 qd");
}

static void test_two_instances(void) {
  static annsym_state a, b, alone;
  annsym_params p;
  annsym_input in_a, in_b;
  annsym_real ta[ANNSYM_N], tb[ANNSYM_N], t1[ANNSYM_N];
  int i, same = 1, rc = 0;
  annsym_params_default(&p);
  annsym_init(&a, &p);
  annsym_init(&b, &p);
  annsym_init(&alone, &p);
  for (i = 0; i < 200; ++i) {
    sample_input(&in_a, 0.01 * i);
    sample_input(&in_b, 1.0 - 0.02 * i);
    in_b.x[0] += (annsym_real)0.05;
    rc |= annsym_step(&a, &p, &in_a, ta);
    rc |= annsym_step(&b, &p, &in_b, tb);
    rc |= annsym_step(&alone, &p, &in_a, t1);
    same = same && memcmp(ta, t1, sizeof ta) == 0;
  }
  same = same && memcmp(annsym_V(&a), annsym_V(&alone), sizeof(annsym_real) * NV) == 0;
  same = same && memcmp(annsym_W(&a), annsym_W(&alone), sizeof(annsym_real) * NW) == 0;
  check(rc == 0, "two_instances_ok", "a step failed");
  check(same, "two_instances_independent", "interleaving changed the result");
  check(memcmp(annsym_V(&a), annsym_V(&b), sizeof(annsym_real) * NV) != 0, "two_instances_differ",
        "different inputs gave equal states");
}

static void test_check_state(void) {
  static annsym_state s, bad;
  annsym_params p;
  annsym_input in;
  annsym_real tau[ANNSYM_N], trW, trV;
  int i, rc = 0, worst = ANNSYM_OK, active = 0;
  annsym_params_default(&p);
  /* small bounds: the projection of (26)-(27) is active after a few samples */
  p.W_m = (annsym_real)1e-2;
  p.V_m = (annsym_real)1e-3;
  annsym_init(&s, &p);
  for (i = 0; i < 2000; ++i) {
    int c;
    sample_input(&in, 0.001 * i);
    rc |= annsym_step(&s, &p, &in, tau);
    c = annsym_check_state(&s, &p);
    if (c != ANNSYM_OK) worst = c;
    annsym_traces(&s, &p, &trW, &trV);
    if (trV > (annsym_real)0.999 * p.V_m && trW > (annsym_real)0.999 * p.W_m) active = 1;
  }
  check(rc == 0, "projection_steps_ok", "a step failed");
  check(active, "projection_active", "the traces never reached their bounds");
  expect(worst, ANNSYM_OK, "projection_keeps_bounds");
  memcpy(&bad, &s, sizeof s);
  bad.buf[bad.cur].V[17] = (annsym_real)NAN;
  expect(annsym_check_state(&bad, &p), ANNSYM_ERR_STATE, "check_state_nan");
  memcpy(&bad, &s, sizeof s);
  bad.buf[bad.cur].phi_hat[2] = p.phi_hi[2] + 1;
  expect(annsym_check_state(&bad, &p), ANNSYM_ERR_STATE_PHI, "check_state_phi");
  memcpy(&bad, &s, sizeof s);
  for (i = 0; i < NV; ++i) bad.buf[bad.cur].V[i] *= (annsym_real)1.01;
  expect(annsym_check_state(&bad, &p), ANNSYM_ERR_STATE_TRACE, "check_state_trace");
}

static void test_strerror(void) {
  int code, ok = 1;
  for (code = 0; code >= -13; --code) ok = ok && annsym_strerror(code) != NULL && strcmp(annsym_strerror(code), "unknown annsym error code") != 0;
  check(ok, "strerror_known", "a code has no message");
  check(annsym_strerror(-999) != NULL, "strerror_unknown", "NULL message");
}

int main(void) {
  test_params();
  test_initial_weights();
  test_step_errors();
  test_numeric_error();
  test_two_instances();
  test_check_state();
  test_strerror();
  printf("sizeof_state %lu\n", (unsigned long)sizeof(annsym_state));
  printf("sizeof_params %lu\n", (unsigned long)sizeof(annsym_params));
  return failures;
}
