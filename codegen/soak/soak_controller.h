/* Soak: the precision-neutral controller interface of soak_controller.c, declared for
 * both builds linked into the soak program (soak_double_*, soak_float_*). */
#ifndef SOAK_CONTROLLER_H
#define SOAK_CONTROLLER_H

/** Independent controller instances per build (closed loop and shadow). */
#define SOAK_INSTANCES 2
/** Inputs of one sample: q, qd, x, xd, xd_dot, xd_ddot (3 each). */
#define SOAK_INPUTS 18

#define SOAK_DECLARE(P)                                                                   \
  const char *P##precision(void);                                                         \
  int P##init(int k, double Ts);                                                          \
  int P##step(int k, const double in[SOAK_INPUTS], double tau[3]);                        \
  int P##check_state(int k);                                                              \
  int P##bounds(int k, double *trace_W, double *trace_V, double *W_m, double *V_m);       \
  int P##phi(int k, double phi[4], double lo[4], double hi[4]);                           \
  const char *P##strerror(int code);

SOAK_DECLARE(soak_double_)
SOAK_DECLARE(soak_float_)

#endif /* SOAK_CONTROLLER_H */
