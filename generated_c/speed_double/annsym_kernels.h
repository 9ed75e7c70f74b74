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

/* ctl_sigmoid:(a)->(sigma) SXFunction */
static inline casadi_real annsym_k_sigmoid(casadi_real a) {
  const casadi_real t0 = (-a);
  const casadi_real t1 = exp(t0);
  const casadi_real t2 = (1.0+t1);
  const casadi_real t3 = (1./t2);
  return t3;
}

/* ctl_bias:(w[3],e2[3],gamma)->(acc_next[7],w_W) SXFunction */
static inline void annsym_k_bias(const casadi_real *w, const casadi_real *e2, casadi_real gamma, casadi_real *acc_next, casadi_real *w_W) {
  const casadi_real t0 = (w[0]*e2[0]);
  const casadi_real t1 = (w[1]*e2[1]);
  const casadi_real t2 = (t0+t1);
  const casadi_real t3 = (w[2]*e2[2]);
  const casadi_real t4 = (t2+t3);
  acc_next[0] = w[0];
  acc_next[1] = w[1];
  acc_next[2] = w[2];
  acc_next[3] = t4;
  acc_next[4] = 0.0;
  acc_next[5] = 0.0;
  acc_next[6] = gamma;
  w_W[0] = gamma;
}

/* ctl_column:(acc[7],a,sigma,w[3],e2[3],gamma)->(acc_next[7],w_W,u) SXFunction */
static inline void annsym_k_column(const casadi_real *acc, casadi_real a, casadi_real sigma, const casadi_real *w, const casadi_real *e2, casadi_real gamma, casadi_real *acc_next, casadi_real *w_W, casadi_real *u) {
  const casadi_real t0 = (w[0]*sigma);
  const casadi_real t1 = (acc[0]+t0);
  const casadi_real t2 = (w[1]*sigma);
  const casadi_real t3 = (acc[1]+t2);
  const casadi_real t4 = (w[2]*sigma);
  const casadi_real t5 = (acc[2]+t4);
  const casadi_real t6 = (1.0-sigma);
  const casadi_real t7 = (sigma*t6);
  const casadi_real t8 = (t7*a);
  const casadi_real t9 = (sigma-t8);
  const casadi_real t10 = (w[0]*e2[0]);
  const casadi_real t11 = (w[1]*e2[1]);
  const casadi_real t12 = (t10+t11);
  const casadi_real t13 = (w[2]*e2[2]);
  const casadi_real t14 = (t12+t13);
  const casadi_real t15 = (t9*t14);
  const casadi_real t16 = (acc[3]+t15);
  const casadi_real t17 = (t14*t7);
  const casadi_real t18 = (t17*a);
  const casadi_real t19 = (acc[4]+t18);
  const casadi_real t20 = (t17*t17);
  const casadi_real t21 = (acc[5]+t20);
  const casadi_real t22 = (t9*gamma);
  const casadi_real t23 = (t9*t22);
  const casadi_real t24 = (acc[6]+t23);
  acc_next[0] = t1;
  acc_next[1] = t3;
  acc_next[2] = t5;
  acc_next[3] = t16;
  acc_next[4] = t19;
  acc_next[5] = t21;
  acc_next[6] = t24;
  w_W[0] = t22;
  u[0] = t17;
}

#endif /* ANNSYM_KERNELS_H */
