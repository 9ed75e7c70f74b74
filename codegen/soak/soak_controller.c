/* Soak: a precision-neutral face of one generated annsym build, so that the double and the
 * float controller can live in one program. Compiled once per build with
 * -DSOAK_PREFIX=soak_double_ (or soak_float_) against that build's annsym.h; codegen/soak.py
 * then renames the float build's annsym_* symbols (objcopy), so both link side by side.
 * Everything crosses this interface as double; only the public API of annsym.h is used.
 */
#include <stddef.h>

#include "annsym.h"
#include "soak_controller.h"

/* the controller of this build is generated for the soak's robot */
typedef char soak_check_sizes[(ANNSYM_N == SOAK_N && ANNSYM_M == SOAK_M && ANNSYM_P == SOAK_P) ? 1 : -1];

#define SOAK_CAT2(a, b) a##b
#define SOAK_CAT(a, b) SOAK_CAT2(a, b)
#define SOAK_FN(name) SOAK_CAT(SOAK_PREFIX, name)

typedef struct {
  annsym_state state;
  annsym_params params;
} instance;

static instance instances[SOAK_INSTANCES];

static instance *get(int k) { return (k >= 0 && k < SOAK_INSTANCES) ? &instances[k] : NULL; }

const char *SOAK_FN(precision)(void) { return ANNSYM_PRECISION; }

int SOAK_FN(init)(int k, double Ts) {
  instance *c = get(k);
  if (c == NULL) return ANNSYM_ERR_NULL;
  annsym_params_default(&c->params);
  c->params.Ts = (annsym_real)Ts;
  return annsym_init(&c->state, &c->params);
}

int SOAK_FN(step)(int k, const double in[SOAK_INPUTS], double tau[SOAK_N]) {
  instance *c = get(k);
  annsym_input u;
  annsym_real t[ANNSYM_N];
  int i, rc;
  if (c == NULL) return ANNSYM_ERR_NULL;
  for (i = 0; i < ANNSYM_N; ++i) {
    u.q[i] = (annsym_real)in[i];
    u.qd[i] = (annsym_real)in[ANNSYM_N + i];
  }
  for (i = 0; i < ANNSYM_M; ++i) {
    u.x[i] = (annsym_real)in[2 * ANNSYM_N + i];
    u.xd[i] = (annsym_real)in[2 * ANNSYM_N + ANNSYM_M + i];
    u.xd_dot[i] = (annsym_real)in[2 * ANNSYM_N + 2 * ANNSYM_M + i];
    u.xd_ddot[i] = (annsym_real)in[2 * ANNSYM_N + 3 * ANNSYM_M + i];
  }
  rc = annsym_step(&c->state, &c->params, &u, t);
  for (i = 0; i < ANNSYM_N; ++i) tau[i] = (double)t[i];
  return rc;
}

int SOAK_FN(check_state)(int k) {
  instance *c = get(k);
  return c == NULL ? ANNSYM_ERR_NULL : annsym_check_state(&c->state, &c->params);
}

int SOAK_FN(bounds)(int k, double *trace_W, double *trace_V, double *W_m, double *V_m) {
  instance *c = get(k);
  annsym_real tw, tv;
  int rc;
  if (c == NULL) return ANNSYM_ERR_NULL;
  rc = annsym_traces(&c->state, &c->params, &tw, &tv);
  *trace_W = (double)tw;
  *trace_V = (double)tv;
  *W_m = (double)c->params.W_m;
  *V_m = (double)c->params.V_m;
  return rc;
}

int SOAK_FN(phi)(int k, double phi[SOAK_P], double lo[SOAK_P], double hi[SOAK_P]) {
  instance *c = get(k);
  const annsym_real *ph;
  int i;
  if (c == NULL) return ANNSYM_ERR_NULL;
  ph = annsym_phi_hat(&c->state);
  for (i = 0; i < ANNSYM_P; ++i) {
    phi[i] = (double)ph[i];
    lo[i] = (double)c->params.phi_lo[i];
    hi[i] = (double)c->params.phi_hi[i];
  }
  return ANNSYM_OK;
}

const char *SOAK_FN(strerror)(int code) { return annsym_strerror(code); }
