"""The plant step rule (SPEC §7): the RK4 step of the plant is bounded by the stiffness of its
friction, h <= c / max_q λ_max(M(q)⁻¹ K) (annsym.defaults.plant_step_rule), in one place
(annsym.closed_loop.plant_step_for) that every backend takes; the PUMA's step stays 0.1 ms."""

from __future__ import annotations

import numpy as np
import pytest

from annsym import defaults
from annsym.closed_loop import PLANT_STEP, plant_step_for
from annsym.dynamics import FrictionModel
from annsym.robots import load_robot
from annsym.scenario import Scenario
from codegen import host, qemu
from sim.simulate import SimulationConfig, simulate
from tests.arms import ARMS, urdf_path
from tests.tolerances import CODEGEN_CLOSED_LOOP_REL

#: two planar joints; the second one carries 1 N m of Coulomb friction (slope 100 N m s/rad
#: over tanh(q̇/0.01)) and its link's mass lies on its axis, so M is constant:
#: M = [[0.0515, 0.001], [0.001, 0.001]] kg m² (I1 + m1 r1² + I2 + m2 l1², and I2)
STIFF_URDF = """<?xml version="1.0"?>
<robot name="stiff2">
  <link name="base"/>
  <joint name="j1" type="revolute">
    <parent link="base"/><child link="l1"/><axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" effort="10" velocity="2"/>
  </joint>
  <link name="l1">
    <inertial>
      <origin xyz="0.15 0 0"/><mass value="1"/>
      <inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/>
    </inertial>
  </link>
  <joint name="j2" type="revolute">
    <parent link="l1"/><child link="l2"/><origin xyz="0.3 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" effort="10" velocity="2"/>
    <dynamics damping="0" friction="1"/>
  </joint>
  <link name="l2">
    <inertial>
      <mass value="0.2"/>
      <inertia ixx="0.001" iyy="0.001" izz="0.001" ixy="0" ixz="0" iyz="0"/>
    </inertial>
  </link>
  <joint name="tip_joint" type="fixed">
    <parent link="l2"/><child link="tip"/><origin xyz="0.2 0 0"/>
  </joint>
  <link name="tip"/>
</robot>
"""

#: Z1 sampled run [s]: the old plant step (83 µs) let C and Python part by 1e-3 within it
Z1_DURATION = 0.3


def test_rule_on_a_stiff_joint(tmp_path):
    """On the hand-made arm λ = k2 (M⁻¹)_22 = 100 · 0.0515 / (0.0515 · 0.001 − 0.001²) =
    1.0198e5 /s exactly (M constant), above joint 2 alone (k2 / M22 = 1e5 /s): the bound is
    9.806e-6 s, and a 4 kHz sample takes 26 plant steps."""
    path = tmp_path / "stiff2.urdf"
    path.write_text(STIFF_URDF)
    model = load_robot(path, tip="tip")
    rule = defaults.plant_step_rule(model)
    lam = 100.0 * 0.0515 / (0.0515 * 0.001 - 0.001**2)
    assert rule["stiffness_per_s"] == pytest.approx(lam, rel=1e-12)
    assert rule["bound_s"] == pytest.approx(1.0 / lam, rel=1e-12)
    assert rule["joint"] == 2 and rule["joint_stiffness_per_s"] == pytest.approx(1e5, rel=1e-12)
    assert rule["slope"] == pytest.approx(100.0, rel=1e-12)
    scenario = Scenario(robot=model.description)
    assert SimulationConfig(mode="sampled", rate=4000.0).timing(scenario).n_sub == 26
    # without friction there is no bound: the configured step as before
    frictionless = Scenario(robot=model.description, friction=FrictionModel(viscous=False, coulomb=False))
    assert frictionless.plant_step_rule()["bound_s"] == np.inf
    assert plant_step_for(frictionless) == PLANT_STEP


def test_puma_step_unchanged():
    """The PUMA's bound (0.81 ms, joint 1: slope 2,729 N m s/rad) is above both of today's
    steps: 3 plant steps per 4 kHz sample and 0.25 ms continuous, in every backend."""
    puma = Scenario()
    rule = puma.plant_step_rule()
    assert rule["bound_s"] == pytest.approx(8.106e-4, rel=1e-3) and rule["joint"] == 1
    assert plant_step_for(puma) == PLANT_STEP
    sampled = SimulationConfig(mode="sampled").timing(puma)
    assert (sampled.dt, sampled.n_sub) == (1 / 4000, 3)
    continuous = SimulationConfig().timing(puma)
    assert (continuous.dt, continuous.steps_per_log) == (2.5e-4, 4)
    assert host.plant_substeps(4000.0) == 3 == qemu.closed_loop_args(0.1, 4000.0, 1e-3).n_sub


@pytest.fixture(scope="module")
def z1() -> Scenario:
    return Scenario(robot=load_robot(urdf_path("z1"), tip=ARMS["z1"].tip).description)


def test_rule_on_z1(z1):
    """The Z1's URDF friction (1 N m, 2 N m on joint 2) against its light wrist: λ = 1.666e5 /s
    (joint 6 alone, M66 >= 7.6e-4 kg m²: 1.33e5 /s), so h <= 6.0e-6 s: 42 plant steps per 4 kHz
    sample (3 before: hλ = 14 at 83 µs, past RK4's 2.785) and the continuous 0.25 ms step in 42."""
    rule = z1.plant_step_rule()
    assert rule["stiffness_per_s"] == pytest.approx(1.6657e5, rel=1e-4)
    assert rule["bound_s"] == pytest.approx(6.0035e-6, rel=1e-4)
    assert rule["joint"] == 6 and rule["joint_stiffness_per_s"] == pytest.approx(1.3264e5, rel=1e-4)
    assert SimulationConfig(mode="sampled").timing(z1).n_sub == 42
    assert SimulationConfig().timing(z1).dt == pytest.approx(2.5e-4 / 42, rel=1e-15)
    assert host.plant_substeps(z1.sample_rate, z1) == 42
    assert qemu.closed_loop_args(0.1, z1.sample_rate, 1e-3, scenario=z1).n_sub == 42


@pytest.mark.needs_tool("gcc")
def test_z1_c_equals_python(z1, tmp_path):
    """The generated C (double) gives the Python sampled loop's τ and e1 to
    CODEGEN_CLOSED_LOOP_REL relative on the Z1 (3.8e-2 over 1 s with the old step)."""
    py = simulate(z1, SimulationConfig(mode="sampled", duration=Z1_DURATION), quiet=True)
    cols, rows = host.run_closed_loop_c(Z1_DURATION, z1.sample_rate, "double", tmp_path, 1e-3, scenario=z1, quiet=True)
    assert cols == py.columns and rows.shape == py.rows.shape
    np.testing.assert_array_equal(rows[:, 0], py.rows[:, 0])
    for prefix in ("tau", "e1"):
        idx = [cols.index(c) for c in cols if c.startswith(prefix + "_")]
        scale = np.max(np.abs(py.rows[:, idx]), axis=0)
        err = np.max(np.abs(rows[:, idx] - py.rows[:, idx]), axis=0)
        assert np.all(err <= CODEGEN_CLOSED_LOOP_REL * scale), (prefix, err / scale)
