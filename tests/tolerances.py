"""Every numerical tolerance of the test suite, named, with the reason for its size."""

# --- symbolic model (issue: verified PUMA 560 model) ---------------------------------------
# `annsym verify` applies the same bounds at run time: they are defined once, with their
# reasons, in annsym/verify.py.
from annsym.verify import (  # noqa: F401 (re-exported for the tests)
    CLOSED_FORM_REL,
    CORIOLIS_REL,
    ENERGY_MONOTONE_REL,
    ENERGY_REL,
    FK_DH_ABS,
    FK_ZERO_ABS,
    GRAVITY_FD_REL,
    JACOBIAN_FD_REL,
    LITERATURE_ABS,
    MASS_SYMMETRY_REL,
    MDOT_FD_REL,
    MOTOR_INERTIA_ABS,
    REGRESSOR_ABS,
    SKEW_ABS,
)

# --- robots from URDF and data files (issue 10: your arm, not only the PUMA) --------------
#: tip position, tip Jacobian, M, Coriolis vector V q̇ and G of a URDF arm against Pinocchio
#: (an independent implementation: recursive algorithms instead of our Jacobian sums),
#: relative to the largest |entry| of each quantity over the samples. Observed 1e-15
#: (x, J, M, G) and up to 5e-12 (V q̇, a difference of larger terms).
PINOCCHIO_REL = 1e-8
#: a merged rigid body (mass, centre of mass, tensor) against the sum written by hand:
#: a few roundings of products of O(1) numbers.
MERGE_ABS = 1e-14

# --- controller and update laws (issue: controller simulated) -----------------------------
#: the rank-one trace expansion of the sampled step against a direct evaluation.
SAMPLED_STEP_REL = 1e-12
#: a trace that the exact projection put on its bound, relative (a few rounding steps).
TRACE_ON_BOUND_REL = 1e-12
#: d/dt Tr(W Gamma^-1 W^T) on the bound with the projection active (26)/(27), relative to
#: the unprojected rate.
PROJECTED_TRACE_RATE_REL = 1e-12
#: continuous mode: once on its bound, a trace may still grow by the RK4 local error only.
CONTINUOUS_TRACE_HOLD_REL = 1e-9
#: Lemma 1: observed order of the residual in s (expected 2; s^3 terms bias it at s = 1e-2).
LEMMA1_ORDER_ABS = 0.1
#: continuous RK4 at the default step against half that step, on e1 [m].
CONTINUOUS_STEP_E1_ABS = 1e-6
#: identical neurons computed in different vector lanes: the compiler's FMA contraction
#: rounds them differently, by a few ulp per step.
NEURON_SYMMETRY_REL = 1e-12

# --- codegen (issue: generated C, host build and harness) ---------------------------------
#: a generated Function (casadi.external) against the Python Function, double: the same
#: expression graph evaluated in C; only the compiler's rounding differs, relative to the
#: largest entry of each output.
CODEGEN_EXTERNAL_REL = 1e-12
#: the C closed loop (double) against annsym.closed_loop.ClosedLoop, sampled mode, tau and
#: e1 over the first second, relative to each signal's largest magnitude.
CODEGEN_CLOSED_LOOP_REL = 1e-9
#: ... and exactly, for τ, e1, e2, q, q̇, φ̂ at every sample [abs]: annsym.c runs the kernels of
#: the Python stages in their order of summation (blocked loops and their remainders alike),
#: the example's plant is the same CasADi graph, and -std=c99 on x86-64 contracts no FMA. Only
#: the norms of the log differ (the example sums them in its own order: CODEGEN_CLOSED_LOOP_REL).
CODEGEN_BITWISE_ABS = 0.0
#: the float controller against the double one over the paper's 10 s scenario, on e1 [m]
#: (observed about 5e-8 m; float rounding in the network and the weights).
CODEGEN_FLOAT_E1_ABS = 1e-5

# --- embedded (issue: Cortex-M4 build, QEMU closed loop) -----------------------------------
#: the closed loop on the emulated Cortex-M4 against the same program built for the host,
#: both float, τ relative to max |τ| over 0.1 s at 4 kHz. Same source and flags (-std=c99,
#: so no FMA contraction) and IEEE single on both: the only difference is the libm (newlib
#: vs glibc), whose expf/sinf/cosf differ by 1 ulp on about 10 % of arguments; the loop
#: amplifies such a difference in e2 by dτ/de2 = K2 + 2 k_u δ_M²/ε ≈ 2.3e3 N m s/rad.
#: Observed 1.8e-5 (size) and 2.1e-5 (speed).
EMBEDDED_TAU_QEMU_HOST_REL = 1e-4
#: the same firmware run against the Python sampled simulation in double, τ relative to
#: max |τ|: every operation rounded to float instead of double, amplified by the same
#: gain. Observed 6.2e-5.
EMBEDDED_TAU_FLOAT_DOUBLE_REL = 3e-4
#: ... and on the tracking error e1 [m]: float rounding of positions of order 0.5 m is
#: 3e-8 m per operation.
EMBEDDED_E1_ABS = 1e-6
#: the Cortex-M7 double build under QEMU against the same program built for the host in
#: double, τ relative to its largest magnitude: same C, same flags, IEEE double in hardware
#: on both, so only the C libraries differ — newlib's sin, cos, exp, tanh against glibc's,
#: which differ in the last bit for some arguments. The runs are bit for bit equal until the
#: first such argument (sample 213 of the paper's scenario, in e2 through Ĵ), then differ by
#: a few ulp carried through the loop (or absorbed when the plant adds them to q): observed
#: 2.4e-14 over 0.2 s, 1.4e-13 over 1 s.
EMBEDDED_M7_DOUBLE_HOST_REL = 1e-12

# --- reliability (issue 6: fuzzing and soak; codegen/soak.py, tests/integration/test_soak.py)
#: weighted traces over their bounds W_m, V_m in the soak, as a ratio: annsym_check_state
#: allows ANNSYM_TRACE_RTOL, 1e-4 in the float build (1e-12 in double).
SOAK_TRACE_RATIO_MAX = 1 + 1e-4
#: max ||e1|| per report period after the initial transient (x(0) - x_d(0) = 8.7 cm),
#: back-and-forth line with the paper's disturbance, 4 kHz [m]. The hour at 4 kHz (double and
#: float; generated C of 90600f7, eaeae5e, 15c7fd0: identical figures) stays in 7.2-9.95 mm
#: per minute without growth; twice that, so that a controller losing track fails.
SOAK_E1_STEADY_MAX = 0.02
#: ||e1_float - e1_double|| of the two closed loops over one 20 s period [m]: float
#: rounding of positions of order 0.5 m (3e-8 m per operation) fed back through the loop
#: and accumulated in the adaptive state; the same bound as CODEGEN_FLOAT_E1_ABS over the
#: paper's 10 s. Observed 3.3e-7 m over 20 s, 1.1e-6 m in minute 1. Over the hour it
#: keeps growing slowly (4.75e-5 m in minute 60): this is a one-period bound.
SOAK_FLOAT_E1_ABS = 1e-5
#: ||tau_C - tau_A|| of the float shadow fed the double loop's measurements, relative to
#: max ||tau_A|| (350 N m in the transient), over one 20 s period: per-sample rounding
#: amplified by dtau/de2 = K2 + 2 k_u delta_M^2 / epsilon = 2.3e3 N m s/rad (as
#: EMBEDDED_TAU_FLOAT_DOUBLE_REL, 3e-4) plus the rounding accumulated in W, V and phi_hat
#: over the period, which nothing feeds back in the shadow. Observed 0.15 N m (4.2e-4).
#: The accumulated part grows over the hour (13.9 N m in minute 60): one-period bound.
SOAK_FLOAT_TAU_REL = 2e-3
#: |phi_hat_float - phi_hat_double| (shadow against the double loop) at the end of each
#: period of the 20 s run [m]: eq. (25) integrates Y_J^T e1 with e1 rounded to float
#: (3e-8 m) at Gamma_beta = 2 for 8e4 samples. Observed 2.0e-5 m at 20 s, 2.4e-5 m at 60 s.
SOAK_FLOAT_PHI_ABS = 1e-4

# --- robustness studies (issue 13: annsym study) -------------------------------------------
#: the study plant (Newton–Euler projection of the bias, locked links merged, payload as a
#: separate point mass, tanh through exp) against RobotModel's forward dynamics of a
#: description that carries the same data (Christoffel symbols, payload merged into the tip
#: link), relative to the largest |q̈|: the same physics in another order of operations.
#: Observed up to 1e-15.
STUDY_PLANT_REL = 1e-11
#: a study row against annsym simulate of the sample's scenario (the Python closed loop, 1 ms
#: log): the engine runs the generated C controller (bit for bit the Python step) and the
#: study plant, so only the plant's rounding and gcc's -O3 contraction differ. Observed 1e-14.
STUDY_ROW_REL = 1e-9

# --- MuJoCo as an independent plant (issue 13, item 4; sim/mujoco_model.py, sim/mujoco_plant.py)
#: M(q), G(q) (qfrc_bias at q̇ = 0), V(q, q̇)q̇ + G (qfrc_bias), the viscous friction
#: (qfrc_passive) and the tip position of MuJoCo's model — its own frame composition and
#: recursive algorithms (composite rigid body, recursive Newton-Euler) — against our Jacobian
#: sums, relative to the largest |entry| of each quantity over the samples. Observed ≤ 2e-15.
MUJOCO_MODEL_REL = 1e-12
#: e1 of the paper's scenario without friction over 2 s, sampled controller at 4 kHz, MuJoCo
#: against the symbolic plant [m]. Both integrate eq. (4) by RK4 with the same sub-step and τ_ed
#: at the same stage times (MuJoCo's control callback); only the rounding of two algorithms for
#: M⁻¹(τ − V q̇ − G − τ_ed) differs, fed back through the loop for 8000 samples. Observed 3.3e-16 m
#: (the issue's goal: 0.5 mm; with τ_ed held at each step's midpoint instead: 6.9e-11 m).
MUJOCO_PLANT_E1_ABS = 1e-12
#: max |Δτ| per joint for t ≥ 1 s of the paper's scenario with friction, MuJoCo against the
#: symbolic plant, relative to the Coulomb mean |G|(Tc+ + Tc−)/2 MuJoCo leaves out: the rest
#: is the closed loop's reaction to the two models' different histories (the tanh switch and
#: the soft constraint in the transient). Observed (1.255, 2.999, 0.732) against (1.252, 2.965,
#: 0.725) N m: ≤ 1.2 %.
MUJOCO_COULOMB_MEAN_REL = 0.05

# --- realistic sensing (issue 12, item 6) ---------------------------------------------------
#: the logged differentiated-encoder velocity against a numpy recursion of the same filter
#: v_k = α v_(k−1) + β (q_m,k − q_m,(k−1)), relative to max |q̇_m|: the same IEEE operations
#: (observed 0; a fused multiply-add in the compiled rollout would differ by an ulp per sample).
SENSING_FILTER_REL = 1e-12
#: an encoder reading q_m = floor(q / r + o) r divided by the count r, against the nearest
#: integer [counts]: two roundings of a product of ≤ 1e5 counts (observed ≤ 2e-11).
SENSING_GRID_COUNTS = 1e-9

# --- derived defaults and tune (issue 18: defaults that track like the paper) -------------
#: the chain reach against a sum of link lengths written by hand: a few roundings of O(1) m.
REACH_ABS = 1e-12
#: the derived gains against the rule's formula evaluated in the test: a few roundings.
DERIVED_RULE_REL = 1e-12
#: the goal itself (not a tolerance; issue 18): max ‖e1‖ for t ≥ 2 s of a 4 s sampled run
#: at most this fraction of the arm's reach, with at most this fraction of samples saturated.
TRACKING_GOAL_REACH_FRACTION = 0.005
SATURATED_GOAL_FRACTION = 0.01
