/* libFuzzer harness over the public annsym C API (annsym.h): annsym_init, annsym_step,
 * annsym_check_params, annsym_check_state. Built by codegen/fuzz.py against one generated
 * build (speed_double or speed_float) with -fsanitize=fuzzer,address,undefined.
 *
 * The fuzz input is a byte program (format below, written by tests/fuzz/corpus.py). After
 * every call the harness checks the contract of annsym.h and aborts (so that libFuzzer
 * records the input) when it is broken:
 *   - tau is finite after every annsym_step, whatever the return code;
 *   - annsym_check_state(s, p_ok) == ANNSYM_OK, where p_ok is the parameter set the state
 *     was last accepted under (annsym_init or a step that returned >= 0);
 *   - a step that returns an error (< 0) leaves phi_hat, W and V bit for bit unchanged;
 *   - a step with parameters that fail annsym_check_params returns an error;
 *   - a step with valid parameters and a non-finite input returns ANNSYM_ERR_INPUT and the
 *     safe torque tau_i = -K2_i qd_i (0 where that is not finite);
 *   - NULL arguments give ANNSYM_ERR_NULL, an uninitialised state ANNSYM_ERR_UNINIT;
 *   - a successful annsym_init gives a state that passes annsym_check_state;
 *   - after a successful step annsym_last_tau is the returned tau, e1 and e2 are finite.
 *
 * Input format (every read past the end yields 0, so every byte string is a program):
 *   header: flags (bit 0: W0 given, bit 1: V0 given); for each given matrix a value v and a
 *           pattern byte (entries v * pattern); n = byte % 4 parameter edits; annsym_init.
 *   then ops until the input ends, one byte each (op % 16):
 *     0-9  step: a mask byte (bit i: input vector i is edited), per edited vector 3 values
 *     10   parameter edit: field byte, element byte, value
 *     11   parameters back to the last accepted set
 *     12   annsym_init with the current parameters
 *     13   NULL-argument calls
 *     14   step on an uninitialised state
 *     15   repeat the last input for 1 + byte % 64 steps
 *   value: selector byte (% 16), then its payload: nominal, nominal +- small, nominal
 *          scaled, NaN, +-Inf, +-0, subnormal, smallest normal, largest finite, 10^k, raw
 *          bits, nominal + 10^k.
 */
#include <float.h>
#include <math.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "annsym.h"

#define MAX_STEPS 4000 /* steps per input: keeps one execution below ~0.1 s */
#define NW (ANNSYM_N * (ANNSYM_NH + 1))
#define NV (ANNSYM_NH * ANNSYM_NZ)

typedef struct {
  const uint8_t *data;
  size_t size, pos;
} reader;

static unsigned next_byte(reader *r) { return r->pos < r->size ? r->data[r->pos++] : 0u; }

static int at_end(const reader *r) { return r->pos >= r->size; }

static annsym_real real_max(void) { return sizeof(annsym_real) == sizeof(float) ? (annsym_real)FLT_MAX : (annsym_real)DBL_MAX; }

static annsym_real real_min(void) { return sizeof(annsym_real) == sizeof(float) ? (annsym_real)FLT_MIN : (annsym_real)DBL_MIN; }

static annsym_real real_eps(void) { return sizeof(annsym_real) == sizeof(float) ? (annsym_real)FLT_EPSILON : (annsym_real)DBL_EPSILON; }

/* 10^k for k in [-30, 30] (within float range) with a sign. */
static annsym_real power_of_ten(reader *r) {
  unsigned b = next_byte(r);
  annsym_real v = (annsym_real)pow(10.0, (double)((int)((b & 0x7fu) % 61u) - 30));
  return (b & 0x80u) ? -v : v;
}

static annsym_real decode_value(reader *r, annsym_real nominal) {
  unsigned sel = next_byte(r) % 16u;
  annsym_real v;
  switch (sel) {
    case 1: return nominal + (annsym_real)((int8_t)next_byte(r)) * (annsym_real)1e-3 * (1 + (annsym_real)fabs((double)nominal));
    case 2: return nominal * (1 + (annsym_real)((int8_t)next_byte(r)) / 64);
    case 3: return (annsym_real)NAN;
    case 4: return (annsym_real)INFINITY;
    case 5: return -(annsym_real)INFINITY;
    case 6: return 0;
    case 7: return -(annsym_real)0.0;
    case 8: v = real_min() * real_eps() * (annsym_real)(1 + next_byte(r) % 255u); return (next_byte(r) & 1u) ? -v : v;
    case 9: return (next_byte(r) & 1u) ? -real_min() : real_min();
    case 10: return (next_byte(r) & 1u) ? -real_max() : real_max();
    case 11: return power_of_ten(r);
    case 12: {
      unsigned char bytes[sizeof(annsym_real)];
      size_t k;
      for (k = 0; k < sizeof bytes; ++k) bytes[k] = (unsigned char)next_byte(r);
      memcpy(&v, bytes, sizeof v);
      return v;
    }
    case 13: return nominal + power_of_ten(r);
    default: return nominal; /* 0, 14, 15: keep the plausible value */
  }
}

/* ANNSYM_FUZZ_TRACE=1 in the environment prints every step's input and return code and
 * every parameter edit to stderr (for reports; set when replaying one input) */
static int tracing = -1;

static int trace_on(void) {
  if (tracing < 0) tracing = getenv("ANNSYM_FUZZ_TRACE") != NULL;
  return tracing;
}

static void trace_vec(const char *name, const annsym_real *x, int n) {
  int k;
  fprintf(stderr, " %s", name);
  for (k = 0; k < n; ++k) fprintf(stderr, "%c%.17g", k ? ',' : '=', (double)x[k]);
}

static void fail(const char *what, int rc, long step) {
  fprintf(stderr, "annsym_fuzz: %s (rc = %d: %s) at step %ld [%s]\n", what, rc, annsym_strerror(rc), step, ANNSYM_PRECISION);
  abort();
}

/* the editable parameter fields of annsym_params */
typedef struct {
  size_t offset;
  int count;
} field;

#define FIELD(name) { offsetof(annsym_params, name), (int)(sizeof(((annsym_params *)0)->name) / sizeof(annsym_real)) }
static const field fields[] = {
  FIELD(K1), FIELD(K2), FIELD(lambda), FIELD(gamma_beta), FIELD(gamma_w), FIELD(gamma_v),
  FIELD(W_m), FIELD(V_m), FIELD(delta_M), FIELD(epsilon), FIELD(k_u), FIELD(phi_lo),
  FIELD(phi_hi), FIELD(dls_threshold), FIELD(dls_damping), FIELD(Ts), FIELD(phi0),
};
#define NFIELDS ((unsigned)(sizeof fields / sizeof fields[0]))

static void edit_param(reader *r, annsym_params *p) {
  unsigned which = next_byte(r) % NFIELDS, element;
  const field *f = &fields[which];
  annsym_real *slot;
  element = next_byte(r) % (unsigned)f->count;
  slot = (annsym_real *)((char *)p + f->offset) + element;
  *slot = decode_value(r, *slot);
  if (trace_on()) fprintf(stderr, "param field %u [%u] = %.17g\n", which, element, (double)*slot);
}

typedef struct {
  annsym_real phi[ANNSYM_P], W[NW], V[NV];
} snapshot;

static void take(snapshot *snap, const annsym_state *s) {
  memcpy(snap->phi, annsym_phi_hat(s), sizeof snap->phi);
  memcpy(snap->W, annsym_W(s), sizeof snap->W);
  memcpy(snap->V, annsym_V(s), sizeof snap->V);
}

static int same(const snapshot *a, const snapshot *b) { return memcmp(a, b, sizeof *a) == 0; }

static int vec_finite(const annsym_real *x, int n) {
  int k;
  for (k = 0; k < n; ++k) {
    if (!isfinite(x[k])) return 0;
  }
  return 1;
}

static int input_finite(const annsym_input *in) {
  return vec_finite(in->q, 3) && vec_finite(in->qd, 3) && vec_finite(in->x, 3) && vec_finite(in->xd, 3) &&
         vec_finite(in->xd_dot, 3) && vec_finite(in->xd_ddot, 3);
}

/* the fuzzer's whole world, static so that the 33 kB state is not on the stack */
static annsym_state state, uninit_state;
static annsym_params params, params_ok;
static annsym_real W0[NW], V0[NV];
static snapshot before, after;

static void fill_matrix(reader *r, annsym_real *M, int n) {
  annsym_real v = decode_value(r, (annsym_real)0.1);
  unsigned pattern = next_byte(r);
  int k;
  for (k = 0; k < n; ++k) M[k] = v * (annsym_real)((int)((unsigned)k * (pattern | 1u) % 11u) - 5) / 5;
}

static void init_or_default(long step) {
  int rc = annsym_init(&state, &params);
  if (rc == ANNSYM_OK) {
    params_ok = params;
  } else {
    if (rc > 0) fail("annsym_init returned a positive code", rc, step);
    annsym_params_default(&params);
    rc = annsym_init(&state, &params);
    if (rc != ANNSYM_OK) fail("annsym_init rejected the default parameters", rc, step);
    params_ok = params;
  }
  rc = annsym_check_state(&state, &params_ok);
  if (rc != ANNSYM_OK) fail("state after a successful annsym_init fails annsym_check_state", rc, step);
}

/* one annsym_step with every check of the contract */
static void checked_step(const annsym_input *in, long step) {
  annsym_real tau[ANNSYM_N];
  int rc, rc_params = annsym_check_params(&params), k;
  take(&before, &state);
  if (trace_on()) {
    trace_vec("before: phi_hat", before.phi, ANNSYM_P);
    fprintf(stderr, "\n");
  }
  tau[0] = tau[1] = tau[2] = (annsym_real)NAN; /* a step that forgets tau is caught */
  rc = annsym_step(&state, &params, in, tau);
  if (trace_on()) {
    fprintf(stderr, "step %ld rc %d", step, rc);
    trace_vec("q", in->q, 3);
    trace_vec("qd", in->qd, 3);
    trace_vec("x", in->x, 3);
    trace_vec("xd", in->xd, 3);
    trace_vec("xd_dot", in->xd_dot, 3);
    trace_vec("xd_ddot", in->xd_ddot, 3);
    trace_vec("tau", tau, 3);
    trace_vec("phi_hat", annsym_phi_hat(&state), ANNSYM_P);
    fprintf(stderr, "\n");
  }
  if (!vec_finite(tau, ANNSYM_N)) fail("non-finite tau", rc, step);
  if (rc_params != ANNSYM_OK && rc >= 0) fail("a step accepted parameters that annsym_check_params rejects", rc, step);
  if (rc < 0) {
    take(&after, &state);
    if (!same(&before, &after)) fail("a failed step changed the adaptive state", rc, step);
  } else {
    params_ok = params;
    /* the accessors report the sample just computed */
    if (memcmp(annsym_last_tau(&state), tau, sizeof tau) != 0) fail("annsym_last_tau differs from the returned tau", rc, step);
    if (!vec_finite(annsym_last_e1(&state), ANNSYM_M) || !vec_finite(annsym_last_e2(&state), ANNSYM_N))
      fail("non-finite e1 or e2 after a successful step", rc, step);
  }
  if (annsym_strerror(rc) == NULL) fail("annsym_strerror returned NULL", rc, step);
  if (rc_params == ANNSYM_OK && !input_finite(in)) {
    if (rc != ANNSYM_ERR_INPUT) fail("a non-finite input did not give ANNSYM_ERR_INPUT", rc, step);
    for (k = 0; k < ANNSYM_N; ++k) {
      annsym_real safe = -params.K2[k] * in->qd[k];
      if (!isfinite(safe)) safe = 0;
      if (memcmp(&safe, &tau[k], sizeof safe) != 0) fail("a non-finite input did not give the safe torque", rc, step);
    }
  }
  rc = annsym_check_state(&state, &params_ok);
  if (rc != ANNSYM_OK) fail("annsym_check_state failed after a step", rc, step);
}

static void null_calls(const annsym_input *in, long step) {
  annsym_real tau[ANNSYM_N];
  int rc;
  take(&before, &state);
  if ((rc = annsym_step(NULL, &params, in, tau)) != ANNSYM_ERR_NULL) fail("annsym_step(NULL state)", rc, step);
  if (!vec_finite(tau, ANNSYM_N)) fail("non-finite tau after annsym_step(NULL state)", rc, step);
  if ((rc = annsym_step(&state, NULL, in, tau)) != ANNSYM_ERR_NULL) fail("annsym_step(NULL params)", rc, step);
  if (!vec_finite(tau, ANNSYM_N)) fail("non-finite tau after annsym_step(NULL params)", rc, step);
  if ((rc = annsym_step(&state, &params, NULL, tau)) != ANNSYM_ERR_NULL) fail("annsym_step(NULL input)", rc, step);
  if (!vec_finite(tau, ANNSYM_N)) fail("non-finite tau after annsym_step(NULL input)", rc, step);
  if ((rc = annsym_step(&state, &params, in, NULL)) != ANNSYM_ERR_NULL) fail("annsym_step(NULL tau)", rc, step);
  if ((rc = annsym_init(NULL, &params)) != ANNSYM_ERR_NULL) fail("annsym_init(NULL state)", rc, step);
  if ((rc = annsym_check_state(NULL, &params)) != ANNSYM_ERR_NULL) fail("annsym_check_state(NULL)", rc, step);
  if ((rc = annsym_check_params(NULL)) != ANNSYM_ERR_NULL) fail("annsym_check_params(NULL)", rc, step);
  take(&after, &state);
  if (!same(&before, &after)) fail("a NULL-argument call changed the adaptive state", rc, step);
}

static void uninit_step(const annsym_input *in, long step) {
  annsym_real tau[ANNSYM_N];
  int rc;
  memset(&uninit_state, 0, sizeof uninit_state);
  rc = annsym_step(&uninit_state, &params, in, tau);
  if (rc != ANNSYM_ERR_UNINIT) fail("annsym_step on a zeroed state did not give ANNSYM_ERR_UNINIT", rc, step);
  if (!vec_finite(tau, ANNSYM_N)) fail("non-finite tau on an uninitialised state", rc, step);
}

/* Edit the input vectors selected by mask; the unedited ones keep their previous values,
 * so a sequence of small edits is a random walk around a plausible sample. */
static void edit_input(reader *r, annsym_input *in) {
  annsym_real *vecs[6];
  unsigned mask = next_byte(r);
  int i, k;
  vecs[0] = in->q;
  vecs[1] = in->qd;
  vecs[2] = in->x;
  vecs[3] = in->xd;
  vecs[4] = in->xd_dot;
  vecs[5] = in->xd_ddot;
  for (i = 0; i < 6; ++i) {
    if (mask & (1u << i)) {
      for (k = 0; k < 3; ++k) vecs[i][k] = decode_value(r, vecs[i][k]);
    }
  }
}

/* x(0) = h(0) and the paper's line at t = 0 (Section 5) */
static const annsym_input nominal_input = {
  {0, 0, 0}, {0, 0, 0}, {0.4521, -0.15005, 0.4318}, {0.4021, -0.2001, 0.3818}, {0.01, 0.03, 0.02}, {0, 0, 0},
};

static void restore_plausible(annsym_input *in) {
  /* a non-finite value is kept for one step only: the next sample starts from nominal */
  if (!input_finite(in)) *in = nominal_input;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
  reader r;
  annsym_input in = nominal_input;
  long steps = 0;
  unsigned flags, n, k;
  r.data = data;
  r.size = size;
  r.pos = 0;

  annsym_params_default(&params);
  flags = next_byte(&r);
  if (flags & 1u) {
    fill_matrix(&r, W0, NW);
    params.W0 = W0;
  }
  if (flags & 2u) {
    fill_matrix(&r, V0, NV);
    params.V0 = V0;
  }
  n = next_byte(&r) % 4u;
  for (k = 0; k < n; ++k) edit_param(&r, &params);
  init_or_default(steps);

  while (!at_end(&r) && steps < MAX_STEPS) {
    unsigned op = next_byte(&r) % 16u;
    if (op <= 9) {
      restore_plausible(&in);
      edit_input(&r, &in);
      checked_step(&in, steps++);
    } else if (op == 10) {
      edit_param(&r, &params);
    } else if (op == 11) {
      params = params_ok;
    } else if (op == 12) {
      init_or_default(steps);
    } else if (op == 13) {
      null_calls(&in, steps);
    } else if (op == 14) {
      uninit_step(&in, steps);
    } else {
      unsigned repeat = 1u + next_byte(&r) % 64u;
      for (k = 0; k < repeat && steps < MAX_STEPS; ++k) checked_step(&in, steps++);
    }
  }
  return 0;
}
