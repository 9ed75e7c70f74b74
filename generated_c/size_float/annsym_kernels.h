/* generated — do not edit. Regenerate with: annsym generate
 * (annsym 0.1.0 code generator, CasADi 3.8.2; see manifest.json) */
#ifndef ANNSYM_KERNELS_H
#define ANNSYM_KERNELS_H

/* ctl_update_entry:(m,alpha,beta,w)->(out) SXFunction */
static inline casadi_real annsym_k_update(casadi_real m, casadi_real alpha, casadi_real beta, casadi_real w) {
  const casadi_real t0 = (alpha*m);
  const casadi_real t1 = (beta*w);
  const casadi_real t2 = (t0-t1);
  return t2;
}

/* ctl_hidden_entry:(acc,v,z)->(out) SXFunction */
static inline casadi_real annsym_k_hidden(casadi_real acc, casadi_real v, casadi_real z) {
  const casadi_real t0 = (v*z);
  const casadi_real t1 = (acc+t0);
  return t1;
}

/* ctl_sumsq_entry:(acc,m)->(out) SXFunction */
static inline casadi_real annsym_k_sumsq(casadi_real acc, casadi_real m) {
  const casadi_real t0 = (m*m);
  const casadi_real t1 = (acc+t0);
  return t1;
}

/* ctl_trace_entry:(acc,colsq,gamma)->(out) SXFunction */
static inline casadi_real annsym_k_trace(casadi_real acc, casadi_real colsq, casadi_real gamma) {
  const casadi_real t0 = (colsq/gamma);
  const casadi_real t1 = (acc+t0);
  return t1;
}

#endif /* ANNSYM_KERNELS_H */
