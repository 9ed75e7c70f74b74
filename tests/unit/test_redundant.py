"""Redundant arms (n > m): the null-space term of (15) with the posture choice of SPEC §8."""

from __future__ import annotations

import numpy as np

from annsym.controller import ControllerBuilder
from annsym.layout import param_inputs
from annsym.params import ControllerParams
from annsym.robots import PLANAR3, PUMA560
from annsym.scenario import Scenario
from sim.simulate import SimulationConfig, simulate

#: Ĵ q̇_d with and without a null-space term, relative to |ẋ_d − K1 e1|: the same linear
#: solves, rounded differently (a few ulp of the O(1) entries of Ĵ Ĵ⁺).
NULL_SPACE_REL = 1e-12


def test_posture_ports_only_for_redundant_arms():
    """k_lambda and q_rest are runtime parameters of a redundant arm only: the PUMA (n = m)
    keeps exactly the paper's parameter list."""
    puma = {p.name for p in param_inputs(Scenario().sizes)}
    planar3 = {p.name for p in param_inputs(Scenario(robot=PLANAR3).sizes)}
    assert "k_lambda" not in puma and "q_rest" not in puma
    assert planar3 - puma == {"k_lambda", "q_rest"}
    assert PUMA560.n == PUMA560.m


def test_null_space_term_leaves_the_task_velocity_unchanged(rng_seed):
    """Ĵ (I − Ĵ⁺Ĵ) λ = 0: with any λ, k_λ and q_rest, Ĵ q̇_d = ẋ_d − K1 e1 (15) at random
    configurations and estimates; λ does change q̇_d."""
    s = Scenario(robot=PLANAR3)
    model = s.model
    b = ControllerBuilder(model, 4)
    rng = np.random.default_rng(rng_seed)
    # a Function of the kinematics stage, with the posture inputs
    kin = b.stage_kinematics
    for q in model.sample_joints(rng, 50):
        phi = model.phi_true * rng.uniform(0.7, 1.3, model.p)
        args = {
            "q": q,
            "qd": np.zeros(3),
            "x": rng.normal(size=2),
            "xd": rng.normal(size=2),
            "xd_dot": rng.normal(size=2),
            "xd_ddot": np.zeros(2),
            "phi_hat": phi,
            "K1": [5.0, 5.0],
            "gamma_beta": [2.0] * 3,
            "phi_lo": model.phi_true * 0.5,
            "phi_hi": model.phi_true * 1.5,
            "dls_threshold": 1e-6,
            "dls_damping": 0.1,
            "Ts": 1e-3,
        }
        J = np.array(model.jacobian(q, phi))
        want = np.ravel(args["xd_dot"]) - 5.0 * (np.ravel(args["x"]) - np.ravel(args["xd"]))
        qd_ds = []
        for lam, k, rest in ((np.zeros(3), 0.0, np.zeros(3)), (rng.normal(size=3), 2.0, rng.normal(size=3))):
            out = kin(**args, **{"lambda": lam, "k_lambda": [k] * 3, "q_rest": rest})
            qd_d = np.ravel(args["qd"]) - np.ravel(np.array(out["e2"]))
            np.testing.assert_allclose(J @ qd_d, want, rtol=0, atol=NULL_SPACE_REL * max(1, np.abs(want).max()))
            qd_ds.append(qd_d)
        assert np.linalg.norm(qd_ds[0] - qd_ds[1]) > 1e-6


def test_posture_term_drives_the_self_motion_to_the_rest_posture():
    """Closed loop on the redundant planar arm with q_rest ≠ q(0): with k_λ > 0 the null-space
    component (I − J⁺J)(q − q_rest) of the posture error decays (the self-motion goes to the
    rest posture) while the task error stays as small as with λ = 0; with k_λ = 0 it does not."""
    base = Scenario(robot=PLANAR3)
    rest = tuple(np.array(base.q0) + np.array([0.3, -0.4, 0.3]))
    config = SimulationConfig(mode="sampled", duration=3.0)
    model = base.model
    runs = {}
    for k in (0.0, 5.0):
        s = base.with_values(params=base.params.with_values(k_lambda=k, q_rest=rest))
        r = simulate(s, config, quiet=True)
        q_end = r.block("q")[-1]
        J = np.array(model.jacobian(q_end, model.phi_true))
        null = np.eye(3) - np.linalg.pinv(J) @ J
        late = r.column("t") >= 1.0
        runs[k] = (np.linalg.norm(null @ (q_end - np.array(rest))), np.max(np.abs(r.block("e1")[late])))
    start = np.linalg.norm(np.array(base.q0) - np.array(rest))
    assert runs[5.0][0] < 0.05 * start and runs[0.0][0] > 0.2 * start
    assert runs[5.0][1] < 2.0 * runs[0.0][1] + 1e-3


def test_params_reject_a_negative_posture_gain():
    """k_lambda ≥ 0 (SPEC §8)."""
    import pytest

    from annsym.params import ParameterError

    with pytest.raises(ParameterError, match="k_lambda: must be finite and >= 0"):
        ControllerParams(k_lambda=-1.0)
