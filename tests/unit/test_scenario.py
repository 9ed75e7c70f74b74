"""The Scenario at the hub: the paper's defaults, validation, derived defaults for other robots."""

from __future__ import annotations

import numpy as np
import pytest

from annsym.params import ControllerParams
from annsym.registry import registry
from annsym.robots import PLANAR2, PUMA560
from annsym.scenario import Scenario, ScenarioError
from annsym.trajectory import PAPER_LINE, Circle, Line


def test_default_is_the_papers_section_5():
    """Scenario() is Section 5 (SPEC §2–3, §6): the PUMA 560, the paper's parameters and line,
    q(0) = 0, τ_ed on with gain 1; nothing derived."""
    s = Scenario()
    assert s.robot == PUMA560 and s.params == ControllerParams()
    assert s.trajectory == PAPER_LINE and s.trajectory_name == "line"
    assert s.q0 == (0.0, 0.0, 0.0) and s.disturbance_gain == 1.0 and s.derived == ()
    xd, v, a = (np.ravel(np.array(x)) for x in s.trajectory_function()(2.0))
    np.testing.assert_allclose(xd, [0.4221, -0.1401, 0.4218], rtol=0, atol=1e-15)
    np.testing.assert_array_equal(v, [0.01, 0.03, 0.02])
    np.testing.assert_array_equal(a, [0.0, 0.0, 0.0])


def test_equal_scenarios_share_one_registry():
    """Two equal scenarios are equal and hash alike; the registry is built once per structure
    (gains are runtime inputs): a new gain reuses the same Functions."""
    a, b = Scenario(), Scenario(trajectory="line", params=ControllerParams())
    assert a == b and hash(a) == hash(b)
    assert registry(a) is registry(b)
    assert registry(a.with_params(K2=(40.0, 40.0, 40.0))) is registry(a)
    assert registry(a.with_params(N_h=8)) is not registry(a)


@pytest.mark.parametrize(
    ("fields", "match"),
    [
        ({"trajectory": "spiral"}, "trajectory: 'spiral' is not one of"),
        ({"q0": (0.0, 0.0)}, "q0: needs 3 finite joint values"),
        ({"q0": (0.0, float("nan"), 0.0)}, "q0: needs 3"),
        ({"disturbance_gain": -1.0}, "disturbance_gain: must be a finite number >= 0"),
        ({"params": ControllerParams(K1=(1.0, 2.0))}, "K1: needs 3 entries"),
        ({"trajectory": Line(start=(0.0, 0.0), velocity=(0.0, 0.0))}, "trajectory: has 2 axes"),
        ({"robot": "puma560"}, "robot: not a robot description"),
    ],
)
def test_bad_fields_are_refused_with_the_field_named(fields, match):
    """Invalid scenario fields raise ScenarioError (a ValueError) naming the field."""
    with pytest.raises(ScenarioError, match=match):
        Scenario(**fields)


def test_derived_defaults_for_a_robot_without_preset():
    """A robot without a preset gets q(0) away from singularities, a circle around x(q0) as the
    default trajectory (x_d(0) one radius off x(q0)) and a scaled disturbance; the scenario
    says which fields were derived."""
    s = Scenario(robot=PLANAR2)
    assert {"q0", "trajectory", "disturbance"} <= set(s.derived)
    model = s.model
    J = np.array(model.jacobian(s.q0, model.phi_true))
    assert abs(np.linalg.det(J)) > 0.1 * np.sum(J * J) / 2  # well away from the stretched arm
    assert isinstance(s.trajectory, Circle)
    x0 = np.ravel(np.array(model.fk(s.q0, model.phi_true)))
    xd0 = np.ravel(np.array(s.trajectory_function()(0.0)[0]))
    assert np.linalg.norm(xd0 - x0) == pytest.approx(s.trajectory.radius, rel=1e-12)
    assert s.disturbance_scale is not None and len(s.disturbance_scale) == 2


def test_derived_controller_parameters_hold_the_sampled_stability_margin():
    """Parameters derived for an untuned arm (annsym.defaults.derived_params; the full rule is
    tests/integration/test_derived_defaults.py): every joint's small-signal gain K2_i + 2 k_u δ²/ε
    is proportional to its effective inertia, and the rate is ≥ 3× the sampled-stability limit
    (SPEC §8), per joint and with the coupling of M."""
    from annsym import defaults

    puma, arm = Scenario(), Scenario(robot=PLANAR2)
    assert {"K1", "K2", "delta_M", "epsilon", "sample_rate"} <= set(arm.derived)
    q = arm.params
    slope = 2 * q.k_u * q.delta_M**2 / q.epsilon
    ratio = (np.array(q.K2) + slope) / defaults.effective_inertia(arm.model)
    np.testing.assert_allclose(ratio, ratio[0], rtol=1e-12)
    assert q.sample_rate >= defaults.RATE_MARGIN * arm.stability_rate()
    assert q.sample_rate >= defaults.RATE_MARGIN * defaults.coupled_stability_rate(
        arm.model, np.array(q.K2), q.delta_M, q.epsilon, q.k_u
    )
    # the PUMA's reference figures are this model's (Property 2 and the gravity load)
    pm1, pm2, _ = defaults.inertia_bounds(puma.model)
    assert pm1 >= defaults.REFERENCE_M1 * 0.98 and pm2 <= defaults.REFERENCE_M2 * 1.02
    assert puma.stability_rate() == pytest.approx(1213, rel=0.02)
