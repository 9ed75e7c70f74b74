"""A shortened soak of the generated C controller, float and double (issue 6: soak).

``python -m codegen.soak --minutes 60`` is the full hour; this test runs one period of the
back-and-forth line (20 s, 80 000 samples at the default 4 kHz) with the same program and
the same checks: the adaptive state stays within (28)–(29) at every sample, the tracking
error stays bounded after the initial transient, and float stays within the documented
tolerance of double (closed loop B vs A, and the shadow C fed A's measurements).
"""

from __future__ import annotations

import numpy as np
import pytest

from annsym.params import ControllerParams
from annsym.robots import PLANAR2
from annsym.scenario import Scenario
from annsym.trajectory import BackAndForthLine, Circle
from codegen.soak import TRAJECTORY_PERIOD, run_soak, soak_trajectory, trajectory_period
from tests.tolerances import (
    SOAK_E1_STEADY_MAX,
    SOAK_FLOAT_E1_ABS,
    SOAK_FLOAT_PHI_ABS,
    SOAK_FLOAT_TAU_REL,
    SOAK_TRACE_RATIO_MAX,
)

#: simulated time of the shortened soak [s]: one full period of the trajectory
SOAK_TEST_SECONDS = TRAJECTORY_PERIOD
#: seconds per row; the first row holds the transient from x(0) != x_d(0)
SOAK_TEST_REPORT = 5.0


@pytest.fixture(scope="module")
def soak(tmp_path_factory):
    return run_soak(SOAK_TEST_SECONDS, report_period=SOAK_TEST_REPORT, workdir=tmp_path_factory.mktemp("soak"))


@pytest.mark.needs_tool("gcc")
def test_soak_runs_every_sample_without_error(soak):
    """Every one of the 3 x 80 000 annsym_step calls returns >= 0 and every
    annsym_check_state after it passes (φ̂ in its box (28), traces within (29))."""
    assert soak.returncode == 0, soak.stderr
    assert len(soak.rows) == round(SOAK_TEST_SECONDS / SOAK_TEST_REPORT)
    np.testing.assert_allclose(soak.column("t_end"), SOAK_TEST_REPORT * np.arange(1, len(soak.rows) + 1))
    assert soak.column("errors").sum() == 0 and soak.column("check_failures").sum() == 0, soak.stderr


@pytest.mark.needs_tool("gcc")
def test_soak_state_within_bounds(soak):
    """Both weighted traces at most their bounds (29) up to the float trace tolerance, φ̂
    inside [φ⁻, φ⁺] (28), sampled at the end of every row."""
    assert soak.column("trace_W_ratio_max").max() <= SOAK_TRACE_RATIO_MAX
    assert soak.column("trace_V_ratio_max").max() <= SOAK_TRACE_RATIO_MAX
    assert soak.column("phi_margin_min").min() >= 0


@pytest.mark.needs_tool("gcc")
def test_soak_tracking_error_bounded(soak):
    """After the transient (first row), max ‖e1‖ per row stays below the bound, for the
    double and the float closed loop (the tracking result of Theorem 1 under τ_ed)."""
    for name in ("e1_A_max", "e1_B_max"):
        assert soak.column(name)[1:].max() <= SOAK_E1_STEADY_MAX, soak.column(name)


@pytest.mark.needs_tool("gcc")
def test_soak_float_close_to_double(soak):
    """Float against double: closed-loop e1 (B vs A), the shadow's torque and φ̂ (C vs A,
    same inputs) within the tolerances documented in tests/tolerances.py."""
    assert soak.column("de1_AB_max").max() <= SOAK_FLOAT_E1_ABS
    tau_scale = soak.column("tau_A_max").max()
    assert soak.column("dtau_AC_max").max() <= SOAK_FLOAT_TAU_REL * tau_scale
    assert soak.column("dphi_AC_end").max() <= SOAK_FLOAT_PHI_ABS


def test_soak_trajectory_is_the_scenarios_made_periodic():
    """A line is driven back and forth (the paper's line for the paper's scenario, period
    TRAJECTORY_PERIOD); a circle is periodic as it is."""
    line = Scenario().trajectory
    periodic = soak_trajectory(line)
    assert periodic == BackAndForthLine(line.start, line.velocity, TRAJECTORY_PERIOD)
    circle = Circle(centre=(0.5, 0.1), radius=0.05, period=7.0)
    assert soak_trajectory(circle) is circle and trajectory_period(circle) == 7.0


@pytest.mark.needs_tool("gcc")
def test_soak_smoke_on_another_robot(tmp_path):
    """planar2 (n = m = p = 2) with N_h = 12 from its q(0) on its line driven back and forth:
    every step and state check passes, the traces stay within (29), φ̂ within (28), and the
    first row's largest error is the initial one, |x(q0) − x_d(0)| (the run starts where the
    scenario does)."""
    params = ControllerParams.for_robot(PLANAR2, N_h=12)
    scenario = Scenario(robot=PLANAR2, params=params, q0=(0.3, 1.4), trajectory="line")
    result = run_soak(2.0, report_period=1.0, workdir=tmp_path, scenario=scenario)
    assert result.returncode == 0, result.stderr
    assert len(result.rows) == 2 and result.column("errors").sum() == result.column("check_failures").sum() == 0
    assert result.column("trace_W_ratio_max").max() <= SOAK_TRACE_RATIO_MAX
    assert result.column("trace_V_ratio_max").max() <= SOAK_TRACE_RATIO_MAX
    assert result.column("phi_margin_min").min() >= 0
    model = scenario.model
    x0 = model.fk(list(scenario.q0), model.phi_true).full().ravel()
    e1_0 = np.linalg.norm(x0 - scenario.trajectory_function()(0)[0].full().ravel())
    assert result.column("e1_A_max")[0] == pytest.approx(e1_0, rel=1e-9)
