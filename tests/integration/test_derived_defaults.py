"""The derived defaults of an arm nobody tuned (annsym.defaults, issue 18): the reach the tracking
goal is measured against, the gain rule and its numbers in summary.json, the coupled
sampled-stability limit (README deviation 13) and the goal itself on a few arms."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

import annsym
from annsym import defaults
from annsym.batch import evaluate
from tests.arms import DATA
from tests.tolerances import (
    DERIVED_RULE_REL,
    REACH_ABS,
    SATURATED_GOAL_FRACTION,
    TRACKING_GOAL_REACH_FRACTION,
)


def _strict(text: str) -> dict:
    """JSON parsed with NaN and ±Infinity refused."""

    def refuse(name: str) -> None:
        raise ValueError(f"non-standard JSON constant {name}")

    return json.loads(text, parse_constant=refuse)


def test_chain_reach_of_hand_checkable_arms():
    """The reach is the distance from the first moving joint to the next and so on to the tip,
    plus prismatic travel: planar2 l1 + l2; the PUMA a2 + ‖(a3, d3, d4)‖ (SPEC §1, wrist locked);
    the SCARA's DH file √(d1² + a1²) + a2 + d3 + √(d4² + a4²) + the quill's travel 0.2 m."""
    assert defaults.chain_reach(annsym.load_robot("planar2")) == pytest.approx(1.0 + 0.8, abs=REACH_ABS)
    puma = 0.4318 + math.sqrt(0.0203**2 + 0.15005**2 + 0.4318**2)
    assert defaults.chain_reach(annsym.load_robot("puma560")) == pytest.approx(puma, abs=REACH_ABS)
    scara = math.hypot(0.4, 0.325) + 0.275 + 0.02 + math.hypot(0.1, 0.05) + 0.2
    assert defaults.chain_reach(annsym.load_robot(str(DATA / "scara_dh.toml"))) == pytest.approx(scara, abs=REACH_ABS)


def test_chain_reach_of_a_urdf_joins_the_moving_joints_origins():
    """For a chain the reach joins the actuated joints' origins and the tip, + prismatic travel:
    the SCARA URDF's elbow, quill, wrist and tool-flange origins (tests/data/robots/scara.urdf)
    and the quill's travel 0.25 m; it bounds ‖x(q) − x(joint 1)‖ over a sample (the triangle
    inequality)."""
    robot = annsym.load_robot(str(DATA / "scara.urdf"), tip="tool0")
    reach = defaults.chain_reach(robot)
    lengths = ((0.325, 0.01, -0.03), (0.275, 0.0, 0.02), (0.0, 0.003, 0.18), (0.02, 0.0, 0.08))
    assert reach == pytest.approx(sum(math.hypot(*v) for v in lengths) + 0.25, abs=REACH_ABS)
    qs = robot.sample_joints(np.random.default_rng(0), 64)
    first = np.array([0.0, 0.0, 0.4])  # the SCARA URDF's shoulder origin above the base
    for q in qs:
        assert np.linalg.norm(np.ravel(robot.fk(q, robot.phi_true).full()) - first) <= reach


def test_derived_gains_follow_the_stated_rule():
    """The rule (annsym.defaults.derived_params): κ = GAIN_RESERVE · 2 f / RATE_MARGIN / ρ,
    K2_i = κ d_i − s, s = 2 k_u δ²/ε = ROBUST_SHARE κ min d, K1 = f / 400; so the rate is
    RATE_MARGIN / GAIN_RESERVE times the coupled sampled-stability limit; the PUMA keeps the
    paper's gains (its preset)."""
    s = annsym.Scenario(robot=annsym.load_robot("planar3").description)
    model, p = s.model, s.params
    assert {"K1", "K2", "delta_M", "epsilon", "sample_rate", "k_lambda"} <= set(s.derived)
    d, rho = defaults.effective_inertia(model), defaults.coupling(model)
    _, _, m_ii = defaults.inertia_bounds(model)
    assert np.all(d <= m_ii * (1 + DERIVED_RULE_REL)) and rho >= 1.0
    kappa = defaults.GAIN_RESERVE * 2 * p.sample_rate / defaults.RATE_MARGIN / rho
    slope = 2 * p.k_u * p.delta_M**2 / p.epsilon
    assert slope == pytest.approx(defaults.ROBUST_SHARE * kappa * d.min(), rel=DERIVED_RULE_REL)
    np.testing.assert_allclose(p.K2, kappa * d - slope, rtol=DERIVED_RULE_REL)
    np.testing.assert_allclose(p.K1, p.sample_rate * defaults.K1_PER_RATE, rtol=DERIVED_RULE_REL)
    limit = defaults.coupled_stability_rate(model, np.array(p.K2), p.delta_M, p.epsilon, p.k_u)
    assert p.sample_rate / limit == pytest.approx(defaults.RATE_MARGIN / defaults.GAIN_RESERVE, rel=1e-9)
    assert limit >= s.stability_rate() * (1 - 1e-12)  # coupling only raises the limit
    puma = annsym.Scenario()
    assert puma.params.K1 == (5.0, 5.0, 5.0) and puma.params.K2 == (50.0, 50.0, 50.0) and puma.derived == ()


def test_effort_limits_become_the_torque_limits():
    """An arm whose description gives effort limits (a URDF's) gets tau_max = "effort"."""
    s = annsym.Scenario(robot=annsym.load_robot(str(DATA / "scara.urdf"), tip="tool0").description)
    assert "tau_max" in s.derived and s.params.tau_max == "effort"
    np.testing.assert_array_equal(s.runtime_vectors()["tau_max"], s.robot.effort_limits)


def test_disturbance_is_scaled_per_joint_by_its_own_load():
    """τ_ed,i is scaled by joint i's own load, max(max_q |G_i| / 37.5 N m, max_q M_ii / 5.296
    kg m²): a joint that neither gravity nor inertia loads gets a small disturbance."""
    model = annsym.load_robot("planar3")
    scale = np.array(defaults.disturbance_scale(model))
    g = np.max(np.abs(evaluate(model.gravity, defaults._samples(model, 256))[0]), axis=0).ravel()
    expected = np.maximum(g / defaults.REFERENCE_GRAVITY, defaults.largest_diagonal_inertia(model) / 5.296)
    np.testing.assert_allclose(scale, expected, rtol=DERIVED_RULE_REL)
    assert scale[-1] < scale[0]  # the distal joint carries less than the proximal one


def test_summary_json_reports_the_rule_and_its_numbers():
    """summary.json["derived_defaults"]: the derived fields, the rule's text and its numbers
    (reach, κ, ρ, d, K1, K2, δ, ε, the rate and both limits), strict JSON."""
    from sim.outputs import summary

    s = annsym.Scenario(robot=annsym.load_robot("planar2").description)
    result = annsym.simulate(s, annsym.SimulationConfig(mode="sampled", duration=0.05), quiet=True, warn=False)
    report = _strict(json.dumps(summary(result)["derived_defaults"], allow_nan=False))
    assert "K2" in report["fields"] and "kappa" in report["rule"]
    assert report["reach_m"] == pytest.approx(1.8, abs=REACH_ABS)  # l1 + l2
    assert report["K2"] == pytest.approx(list(s.params.K2), rel=DERIVED_RULE_REL)
    assert report["rate_over_limit"] >= defaults.RATE_MARGIN
    puma = annsym.simulate(annsym.Scenario(), annsym.SimulationConfig(mode="sampled", duration=0.01), quiet=True)
    assert summary(puma)["derived_defaults"] == {"fields": []}


def test_per_joint_stability_limit_is_optimistic_for_a_coupled_arm():
    """README deviation 13: SPEC §8's per-joint limit T_s ≲ 2 M_ii/(K2_i + s) says a planar3 loop
    with gains ∝ min M_ii at 1.3× its limit is stable; the coupled limit, T_s λ_max(M⁻¹(K2 + sI))
    < 2, says it is not — and it chatters by tens of N m per log row, while half the gains
    (coupled limit below the rate) track."""
    base = annsym.Scenario(robot=annsym.load_robot("planar3").description)
    model, p = base.model, base.params
    _, _, m_ii = defaults.inertia_bounds(model)
    eps = 2 * p.k_u * p.delta_M**2 / 1.0  # a robust slope of 1 N m s/rad: the loop is K2's
    chatter = {}
    for c in (2 * p.sample_rate / 1.3, p.sample_rate / 1.3):
        K2 = tuple(float(v) for v in c * m_ii - 1.0)
        s = base.with_params(K2=K2, epsilon=eps)
        per_joint = s.stability_rate()
        coupled = defaults.coupled_stability_rate(model, np.array(K2), p.delta_M, eps, p.k_u)
        assert per_joint < p.sample_rate  # the per-joint criterion calls both stable
        result = annsym.simulate(s, annsym.SimulationConfig(mode="sampled", duration=1.5), quiet=True, warn=False)
        chatter[c > p.sample_rate] = (coupled, max(annsym.summary(result)["tau_chatter_after_1s_per_joint"]))
    (coupled_hi, chatter_hi), (coupled_lo, chatter_lo) = chatter[True], chatter[False]
    assert coupled_hi > p.sample_rate > coupled_lo
    assert chatter_hi > 10.0 and chatter_lo < 0.1  # [N m per 1 ms row]


@pytest.mark.parametrize(
    "source, tip",
    [("planar2", None), (str(DATA / "scara.urdf"), "tool0")],
)
def test_derived_defaults_meet_the_tracking_goal(source, tip):
    """Issue 18's goal on two arms (the whole zoo: scripts/defaults_table.py and the zoo):
    with the derived defaults alone, max ‖e1‖ for t ≥ 2 s of a 4 s sampled run ≤ 0.5 % of the
    reach, ≤ 1 % of the samples saturated, the rate ≥ RATE_MARGIN × the coupled limit."""
    s = annsym.Scenario(robot=annsym.load_robot(source, tip=tip).description)
    result = annsym.simulate(s, annsym.SimulationConfig(mode="sampled", duration=4.0), quiet=True)
    t, e1 = result.column("t"), result.block("e1")
    worst = float(np.max(np.linalg.norm(e1[t >= 2.0 - 1e-12], axis=1)))
    assert worst <= TRACKING_GOAL_REACH_FRACTION * defaults.chain_reach(s.model)
    assert (annsym.summary(result)["saturated_fraction"] or 0.0) <= SATURATED_GOAL_FRACTION
    p, vec = s.params, s.runtime_vectors()
    limit = defaults.coupled_stability_rate(s.model, vec["K2"], p.delta_M, p.epsilon, p.k_u)
    assert p.sample_rate >= defaults.RATE_MARGIN * limit


def test_a_given_disturbance_scale_is_kept_and_checked():
    """``Scenario(disturbance=...)`` keeps a per-joint scale (a study's sample keeps its base's
    on a changed robot) instead of deriving one, and refuses a wrong size or a negative scale."""
    desc = annsym.load_robot("planar2").description
    s = annsym.Scenario(robot=desc, disturbance=(0.5, 0.25))
    assert s.disturbance_scale == (0.5, 0.25) and "disturbance" not in s.derived
    for bad in ((1.0,), (1.0, -1.0), (1.0, math.nan)):
        with pytest.raises(annsym.ScenarioError, match="disturbance"):
            annsym.Scenario(robot=desc, disturbance=bad)


def test_a_tip_on_the_last_joint_axis_is_refused(tmp_path):
    """A chain whose tip lies on its last joint's axis (example-robot-data's double pendulum
    with tip link2) has J(q) of rank < m at every configuration: the last joint never moves the
    tip, (15) has no solution, and no q(0) can be derived. The scenario is refused with a message
    naming the way out, instead of running from a configuration of manipulability 1e-8."""
    link = (
        '<link name="{}"><inertial><origin xyz="0 0 0.2"/><mass value="1"/>'
        '<inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>'
    )
    joint = (
        '<joint name="{}" type="revolute"><parent link="{}"/><child link="{}"/><origin xyz="{}"/>'
        '<axis xyz="1 0 0"/><limit lower="-3" upper="3" effort="50" velocity="5"/></joint>'
    )
    body = "".join(link.format(n) for n in ("base", "l1", "l2"))
    body += joint.format("j1", "base", "l1", "0 0 0") + joint.format("j2", "l1", "l2", "0 0 0.4")
    path = tmp_path / "pendulum.urdf"
    path.write_text(f'<?xml version="1.0"?><robot name="pendulum">{body}</robot>', encoding="utf-8")
    robot = annsym.load_robot(path, tip="l2", task_axes="yz")
    with pytest.raises(ValueError, match=r"rank < 2 at all .*\(--tip\)"):
        annsym.Scenario(robot=robot.description)
