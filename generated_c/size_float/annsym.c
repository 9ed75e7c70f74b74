/* generated — do not edit. Regenerate with: annsym generate
 * (annsym 0.1.0 code generator, CasADi 3.8.2; see manifest.json) */

/* annsym C API, build "size_float": wraps the CasADi-generated annsym_controller_step. */
#include <math.h>
#include <stddef.h>

#include "annsym.h"

#define casadi_real annsym_real
#define casadi_int int
#include "annsym_controller_casadi.h"

/* The work arrays annsym.h reserves must be the ones the generated function declares. */
typedef char annsym_check_sz_arg[(ANNSYM_SZ_ARG == annsym_controller_step_SZ_ARG) ? 1 : -1];
typedef char annsym_check_sz_res[(ANNSYM_SZ_RES == annsym_controller_step_SZ_RES) ? 1 : -1];
typedef char annsym_check_sz_iw[(ANNSYM_SZ_IW == annsym_controller_step_SZ_IW) ? 1 : -1];
typedef char annsym_check_sz_w[(ANNSYM_SZ_W == annsym_controller_step_SZ_W) ? 1 : -1];

#define ANNSYM_MAGIC 0x616e6e73u

static const annsym_params annsym_default_params = {
  { 5.0f, 5.0f, 5.0f }, /* K1 */
  { 50.0f, 50.0f, 50.0f }, /* K2 */
  { 0.0f, 0.0f, 0.0f }, /* lambda */
  { 2.0f, 2.0f, 2.0f, 2.0f }, /* gamma_beta */
  { 10.0f, 10.0f, 10.0f, 10.0f, 10.0f, 10.0f, 10.0f, 10.0f, 10.0f, 10.0f, 10.0f, 10.0f, 10.0f, 10.0f, 10.0f, 10.0f, 10.0f, 10.0f, 10.0f, 10.0f, 10.0f, 10.0f, 10.0f, 10.0f, 10.0f, 10.0f, 10.0f, 10.0f, 10.0f, 10.0f, 10.0f, 10.0f, 10.0f, 10.0f, 10.0f, 10.0f, 10.0f, 10.0f, 10.0f, 10.0f, 10.0f, 10.0f, 10.0f, 10.0f, 10.0f, 10.0f, 10.0f, 10.0f, 10.0f, 10.0f, 10.0f, 10.0f, 10.0f, 10.0f, 10.0f, 10.0f, 10.0f, 10.0f, 10.0f, 10.0f, 10.0f }, /* gamma_w */
  { 10.0f, 10.0f, 10.0f, 10.0f, 10.0f, 10.0f, 10.0f, 10.0f, 10.0f, 10.0f, 10.0f, 10.0f, 10.0f, 10.0f, 10.0f, 10.0f }, /* gamma_v */
  1000.0f, /* W_m */
  1000.0f, /* V_m */
  20.0f, /* delta_M */
  0.1f, /* epsilon */
  0.2785f, /* k_u */
  { 0.0f, 0.0f, 0.0f, 0.0f }, /* phi_lo */
  { 0.5f, 0.5f, 0.5f, 0.5f }, /* phi_hi */
  0.01f, /* dls_threshold */
  0.1f, /* dls_damping */
  0.00025f, /* Ts = 1 / 4000.0 Hz */
  { 0.1f, 0.1f, 0.1f, 0.1f }, /* phi0 */
  NULL, /* W0 = 0 */
  NULL  /* V0 = 0 */
};

void annsym_params_default(annsym_params *p) {
  if (p != NULL) *p = annsym_default_params;
}

/* 1 when every x[0..n) is finite. A product 0 * x * x * ... stays 0 while every x is finite
 * and becomes NaN at the first Inf or NaN (0 * Inf = NaN, NaN * x = NaN); eight independent
 * products keep the dependency chains short and let the compiler pair them in SIMD lanes. */
static int annsym_all_finite(const annsym_real *x, int n) {
  annsym_real a0 = 0, a1 = 0, a2 = 0, a3 = 0, a4 = 0, a5 = 0, a6 = 0, a7 = 0;
  int k = 0;
  for (; k + 7 < n; k += 8) {
    a0 *= x[k];
    a1 *= x[k + 1];
    a2 *= x[k + 2];
    a3 *= x[k + 3];
    a4 *= x[k + 4];
    a5 *= x[k + 5];
    a6 *= x[k + 6];
    a7 *= x[k + 7];
  }
  for (; k < n; ++k) a0 *= x[k];
  return isfinite(((a0 + a1) + (a2 + a3)) + ((a4 + a5) + (a6 + a7))) ? 1 : 0;
}

static int annsym_all_positive(const annsym_real *x, int n) {
  int k;
  for (k = 0; k < n; ++k) {
    if (!(isfinite(x[k]) && x[k] > 0)) return 0;
  }
  return 1;
}

/* Tr(M G^-1 M^T) = sum_j (sum_i M_ij^2) / g_j for an rows x cols column-major M. */
static annsym_real annsym_weighted_trace(const annsym_real *M, int rows, int cols, const annsym_real *g) {
  annsym_real tr = 0;
  int i, j;
  for (j = 0; j < cols; ++j) {
    annsym_real col = 0;
    for (i = 0; i < rows; ++i) col += M[i + j * rows] * M[i + j * rows];
    tr += col * (1 / g[j]);
  }
  return tr;
}

static int annsym_within(annsym_real trace, annsym_real bound) {
  return trace <= bound * (1 + ANNSYM_TRACE_RTOL);
}

int annsym_check_params(const annsym_params *p) {
  int k;
  if (p == NULL) return ANNSYM_ERR_NULL;
  if (!annsym_all_positive(p->K1, 3)) return ANNSYM_ERR_GAIN; /* K1 > 0 */
  if (!annsym_all_positive(p->K2, 3)) return ANNSYM_ERR_GAIN; /* K2 > 0 */
  if (!annsym_all_finite(p->lambda, 3)) return ANNSYM_ERR_PARAM; /* lambda finite */
  if (!annsym_all_positive(p->gamma_beta, 4)) return ANNSYM_ERR_GAIN; /* gamma_beta > 0 */
  if (!annsym_all_positive(p->gamma_w, 61)) return ANNSYM_ERR_GAIN; /* gamma_w > 0 */
  if (!annsym_all_positive(p->gamma_v, 16)) return ANNSYM_ERR_GAIN; /* gamma_v > 0 */
  if (!annsym_all_positive(&p->W_m, 1)) return ANNSYM_ERR_PARAM; /* W_m > 0 */
  if (!annsym_all_positive(&p->V_m, 1)) return ANNSYM_ERR_PARAM; /* V_m > 0 */
  if (!annsym_all_positive(&p->delta_M, 1)) return ANNSYM_ERR_PARAM; /* delta_M > 0 */
  if (!annsym_all_positive(&p->epsilon, 1)) return ANNSYM_ERR_PARAM; /* epsilon > 0 */
  if (!annsym_all_positive(&p->k_u, 1)) return ANNSYM_ERR_PARAM; /* k_u > 0 */
  if (!annsym_all_finite(p->phi_lo, 4)) return ANNSYM_ERR_PARAM; /* phi_lo finite */
  if (!annsym_all_finite(p->phi_hi, 4)) return ANNSYM_ERR_PARAM; /* phi_hi finite */
  if (!annsym_all_positive(&p->dls_threshold, 1)) return ANNSYM_ERR_PARAM; /* dls_threshold > 0 */
  if (!annsym_all_positive(&p->dls_damping, 1)) return ANNSYM_ERR_PARAM; /* dls_damping > 0 */
  for (k = 0; k < ANNSYM_P; ++k) {
    if (!(p->phi_lo[k] <= p->phi_hi[k])) return ANNSYM_ERR_PARAM;
  }
  if (!annsym_all_positive(&p->Ts, 1)) return ANNSYM_ERR_SAMPLE_PERIOD;
  return ANNSYM_OK;
}

int annsym_init(annsym_state *s, const annsym_params *p) {
  annsym_buffer *b;
  int rc, k, h;
  if (s == NULL || p == NULL) return ANNSYM_ERR_NULL;
  rc = annsym_check_params(p);
  if (rc != ANNSYM_OK) return rc;
  for (k = 0; k < ANNSYM_P; ++k) {
    if (!(isfinite(p->phi0[k]) && p->phi_lo[k] <= p->phi0[k] && p->phi0[k] <= p->phi_hi[k])) return ANNSYM_ERR_PHI0;
  }
  if (p->W0 != NULL) {
    if (!annsym_all_finite(p->W0, 183)) return ANNSYM_ERR_W0;
    if (!annsym_within(annsym_weighted_trace(p->W0, ANNSYM_N, ANNSYM_NH + 1, p->gamma_w), p->W_m)) return ANNSYM_ERR_W0;
  }
  if (p->V0 != NULL) {
    if (!annsym_all_finite(p->V0, 960)) return ANNSYM_ERR_V0;
    if (!annsym_within(annsym_weighted_trace(p->V0, ANNSYM_NH, ANNSYM_NZ, p->gamma_v), p->V_m)) return ANNSYM_ERR_V0;
  }
  for (h = 0; h < 2; ++h) {
    b = &s->buf[h];
    for (k = 0; k < 3; ++k) b->tau[k] = 0;
    for (k = 0; k < 4; ++k) b->phi_hat[k] = 0;
    for (k = 0; k < 183; ++k) b->W[k] = 0;
    for (k = 0; k < 960; ++k) b->V[k] = 0;
    for (k = 0; k < 3; ++k) b->e1[k] = 0;
    for (k = 0; k < 3; ++k) b->e2[k] = 0;
    for (k = 0; k < 1; ++k) b->damped[k] = 0;
  }
  for (k = 0; k < (ANNSYM_SZ_W > 0 ? ANNSYM_SZ_W : 1); ++k) s->w[k] = 0;
  for (k = 0; k < (ANNSYM_SZ_IW > 0 ? ANNSYM_SZ_IW : 1); ++k) s->iw[k] = 0;
  b = &s->buf[0];
  for (k = 0; k < ANNSYM_P; ++k) b->phi_hat[k] = p->phi0[k];
  if (p->W0 != NULL) {
    for (k = 0; k < 183; ++k) b->W[k] = p->W0[k];
  }
  if (p->V0 != NULL) {
    for (k = 0; k < 960; ++k) b->V[k] = p->V0[k];
  }
  s->cur = 0;
  s->magic = ANNSYM_MAGIC;
  return ANNSYM_OK;
}

static int annsym_ready(const annsym_state *s) {
  return s->magic == ANNSYM_MAGIC && (s->cur == 0 || s->cur == 1);
}

/* tau_i = -K2_i qd_i where that is finite, else 0 (p or in may be NULL). */
static void annsym_safe_torque(const annsym_params *p, const annsym_input *in, annsym_real tau[ANNSYM_N]) {
  int k;
  for (k = 0; k < ANNSYM_N; ++k) {
    annsym_real t = 0;
    if (p != NULL && in != NULL) {
      t = -p->K2[k] * in->qd[k];
      if (!isfinite(t)) t = 0;
    }
    tau[k] = t;
  }
}

static int annsym_input_finite(const annsym_input *in) {
  return 1
    && annsym_all_finite(in->q, 3)
    && annsym_all_finite(in->qd, 3)
    && annsym_all_finite(in->x, 3)
    && annsym_all_finite(in->xd, 3)
    && annsym_all_finite(in->xd_dot, 3)
    && annsym_all_finite(in->xd_ddot, 3)
    ;
}

int annsym_step(annsym_state *s, const annsym_params *p, const annsym_input *in, annsym_real tau[ANNSYM_N]) {
  const annsym_real *arg[ANNSYM_SZ_ARG];
  annsym_real *res[ANNSYM_SZ_RES];
  const annsym_buffer *b;
  annsym_buffer *nb;
  int k;
  if (tau == NULL) return ANNSYM_ERR_NULL;
  if (s == NULL || p == NULL || in == NULL) {
    annsym_safe_torque(p, in, tau);
    return ANNSYM_ERR_NULL;
  }
  if (!annsym_ready(s)) {
    annsym_safe_torque(p, in, tau);
    return ANNSYM_ERR_UNINIT;
  }
  if (!annsym_input_finite(in)) {
    annsym_safe_torque(p, in, tau);
    return ANNSYM_ERR_INPUT;
  }
  b = &s->buf[s->cur];
  nb = &s->buf[1 - s->cur];
  /* inputs in the order of controller_step (annsym.layout) */
  arg[0] = in->q;
  arg[1] = in->qd;
  arg[2] = in->x;
  arg[3] = in->xd;
  arg[4] = in->xd_dot;
  arg[5] = in->xd_ddot;
  arg[6] = b->phi_hat;
  arg[7] = b->W;
  arg[8] = b->V;
  arg[9] = p->K1;
  arg[10] = p->K2;
  arg[11] = p->lambda;
  arg[12] = p->gamma_beta;
  arg[13] = p->gamma_w;
  arg[14] = p->gamma_v;
  arg[15] = &p->W_m;
  arg[16] = &p->V_m;
  arg[17] = &p->delta_M;
  arg[18] = &p->epsilon;
  arg[19] = &p->k_u;
  arg[20] = p->phi_lo;
  arg[21] = p->phi_hi;
  arg[22] = &p->dls_threshold;
  arg[23] = &p->dls_damping;
  arg[24] = &p->Ts;
  res[0] = nb->tau;
  res[1] = nb->phi_hat;
  res[2] = nb->W;
  res[3] = nb->V;
  res[4] = nb->e1;
  res[5] = nb->e2;
  res[6] = nb->damped;
  if (annsym_controller_step(arg, res, s->iw, s->w, 0) != 0
      || !annsym_all_finite(nb->tau, 3)
      || !annsym_all_finite(nb->phi_hat, 4)
      || !annsym_all_finite(nb->W, 183)
      || !annsym_all_finite(nb->V, 960)
      || !annsym_all_finite(nb->e1, 3)
      || !annsym_all_finite(nb->e2, 3)
      || !annsym_all_finite(nb->damped, 1)
  ) {
    annsym_safe_torque(p, in, tau);
    return ANNSYM_ERR_NUMERIC;
  }
  s->cur = 1 - s->cur; /* commit */
  for (k = 0; k < ANNSYM_N; ++k) tau[k] = nb->tau[k];
  return ANNSYM_OK;
}

int annsym_check_state(const annsym_state *s, const annsym_params *p) {
  const annsym_buffer *b;
  int k;
  if (s == NULL || p == NULL) return ANNSYM_ERR_NULL;
  if (!annsym_ready(s)) return ANNSYM_ERR_UNINIT;
  b = &s->buf[s->cur];
  if (!annsym_all_finite(b->phi_hat, 4)) return ANNSYM_ERR_STATE;
  if (!annsym_all_finite(b->W, 183)) return ANNSYM_ERR_STATE;
  if (!annsym_all_finite(b->V, 960)) return ANNSYM_ERR_STATE;
  for (k = 0; k < ANNSYM_P; ++k) {
    if (!(p->phi_lo[k] <= b->phi_hat[k] && b->phi_hat[k] <= p->phi_hi[k])) return ANNSYM_ERR_STATE_PHI;
  }
  if (!annsym_within(annsym_weighted_trace(b->W, ANNSYM_N, ANNSYM_NH + 1, p->gamma_w), p->W_m)) return ANNSYM_ERR_STATE_TRACE;
  if (!annsym_within(annsym_weighted_trace(b->V, ANNSYM_NH, ANNSYM_NZ, p->gamma_v), p->V_m)) return ANNSYM_ERR_STATE_TRACE;
  return ANNSYM_OK;
}

int annsym_traces(const annsym_state *s, const annsym_params *p, annsym_real *trace_W, annsym_real *trace_V) {
  const annsym_buffer *b;
  if (s == NULL || p == NULL || trace_W == NULL || trace_V == NULL) return ANNSYM_ERR_NULL;
  if (!annsym_ready(s)) return ANNSYM_ERR_UNINIT;
  b = &s->buf[s->cur];
  *trace_W = annsym_weighted_trace(b->W, ANNSYM_N, ANNSYM_NH + 1, p->gamma_w);
  *trace_V = annsym_weighted_trace(b->V, ANNSYM_NH, ANNSYM_NZ, p->gamma_v);
  return ANNSYM_OK;
}

const annsym_real *annsym_last_tau(const annsym_state *s) {
  return s == NULL ? NULL : s->buf[s->cur].tau;
}

const annsym_real *annsym_phi_hat(const annsym_state *s) {
  return s == NULL ? NULL : s->buf[s->cur].phi_hat;
}

const annsym_real *annsym_W(const annsym_state *s) {
  return s == NULL ? NULL : s->buf[s->cur].W;
}

const annsym_real *annsym_V(const annsym_state *s) {
  return s == NULL ? NULL : s->buf[s->cur].V;
}

const annsym_real *annsym_last_e1(const annsym_state *s) {
  return s == NULL ? NULL : s->buf[s->cur].e1;
}

const annsym_real *annsym_last_e2(const annsym_state *s) {
  return s == NULL ? NULL : s->buf[s->cur].e2;
}

const annsym_real *annsym_last_damped(const annsym_state *s) {
  return s == NULL ? NULL : s->buf[s->cur].damped;
}

const char *annsym_strerror(int code) {
  switch (code) {
    case ANNSYM_OK: return "success";
    case ANNSYM_ERR_NULL: return "a required pointer argument is NULL";
    case ANNSYM_ERR_UNINIT: return "the state was not initialised by annsym_init";
    case ANNSYM_ERR_GAIN: return "a gain (K1, K2, gamma_beta, gamma_w, gamma_v) is not finite and > 0";
    case ANNSYM_ERR_PARAM: return "a parameter is invalid: W_m, V_m, delta_M, epsilon, k_u must be finite and > 0, lambda, phi_lo, phi_hi finite, phi_lo <= phi_hi";
    case ANNSYM_ERR_SAMPLE_PERIOD: return "the sample period Ts is not finite and > 0";
    case ANNSYM_ERR_PHI0: return "the initial estimate phi0 is not finite or outside [phi_lo, phi_hi] (eq. 28)";
    case ANNSYM_ERR_W0: return "the initial weights W0 are not finite or Tr(W0 Gw^-1 W0^T) > W_m (eq. 29a)";
    case ANNSYM_ERR_V0: return "the initial weights V0 are not finite or Tr(V0 Gv^-1 V0^T) > V_m (eq. 29b)";
    case ANNSYM_ERR_INPUT: return "an input is not finite: state unchanged, safe torque returned";
    case ANNSYM_ERR_NUMERIC: return "the controller produced a non-finite value: state unchanged, safe torque returned";
    case ANNSYM_ERR_STATE: return "a state entry is not finite";
    case ANNSYM_ERR_STATE_PHI: return "the estimate phi_hat is outside [phi_lo, phi_hi] (eq. 28)";
    case ANNSYM_ERR_STATE_TRACE: return "a weighted trace exceeds its bound W_m or V_m beyond ANNSYM_TRACE_RTOL (eq. 29)";
    default: return "unknown annsym error code";
  }
}
