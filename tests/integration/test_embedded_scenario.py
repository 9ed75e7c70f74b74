"""The emulated Cortex-M4F runs the closed loop of any scenario, not only the paper's.

A robot with n = m = p = 2 (planar2), N_h = 12, its own q(0), its derived line and its
derived disturbance: the firmware is generated for that structure, runs on QEMU and is
compared with the host build of the same program and with the Python sampled loop, with the
tolerances of the paper's scenario (test_embedded_qemu.py). Runs are short (0.1 s at 4 kHz).
"""

from __future__ import annotations

import subprocess

import numpy as np
import pytest

from annsym.cli import main as annsym_main
from annsym.closed_loop import log_columns
from annsym.params import ControllerParams
from annsym.registry import registry
from annsym.robots import PLANAR2
from annsym.scenario import Scenario
from codegen import qemu
from codegen.embedded.plant import plant_functions
from sim.outputs import read_csv
from sim.simulate import SimulationConfig, simulate
from tests import tolerances as tol

DURATION = 0.1
RATE = 4000.0
LOG_PERIOD = 1e-3
#: well inside the workspace (the elbow at 1.4 rad, far from the stretched q2 = 0)
Q0 = (0.3, 1.4)


def needs_qemu(test):
    """The cross compiler and QEMU (tests/conftest.py skips with the install command)."""
    return pytest.mark.needs_tool("arm-none-eabi-gcc")(pytest.mark.needs_tool("qemu-system-arm")(test))


@pytest.fixture(scope="module")
def scenario():
    params = ControllerParams.for_robot(PLANAR2, N_h=12)
    return Scenario(robot=PLANAR2, params=params, q0=Q0, trajectory="line")


@pytest.fixture(scope="module")
def runs(scenario, tmp_path_factory):
    work = tmp_path_factory.mktemp("qemu-planar2")
    m4 = qemu.run_closed_loop_qemu(DURATION, RATE, work, LOG_PERIOD, scenario=scenario)
    host = qemu.run_closed_loop_host(DURATION, RATE, work, LOG_PERIOD, scenario=scenario)
    return m4, host


@pytest.fixture(scope="module")
def python_sampled(scenario):
    config = SimulationConfig(mode="sampled", duration=DURATION, rate=RATE, log_period=LOG_PERIOD)
    return simulate(scenario, config, quiet=True)


def _block(columns, rows, name, k):
    return rows[:, [columns.index(f"{name}_{i}") for i in range(1, k + 1)]]


def test_plant_increment_is_the_registry_step(scenario):
    """The firmware's plant Function is the increment of the registry's ``plant_step`` (RK4
    of eq. 4): q + dq, q̇ + dq̇ equal its result to double rounding, for the robot of the
    scenario and the paper's."""
    rng = np.random.default_rng(20261215)
    for s in (scenario, Scenario()):
        n = s.robot.n
        step = registry(s).plant["plant_step"]
        inc = plant_functions(s)["fw_plant_increment"]
        for _ in range(3):
            q, qd, tau = rng.normal(size=n), rng.normal(size=n), 20 * rng.normal(size=n)
            full = [v.full().ravel() for v in step(0.37, q, qd, tau, 1.0, 1e-4)]
            dq, dqd = (v.full().ravel() for v in inc(0.37, q, qd, tau, 1.0, 1e-4))
            np.testing.assert_allclose(q + dq, full[0], rtol=0, atol=1e-15)
            np.testing.assert_allclose(qd + dqd, full[1], rtol=0, atol=1e-14)


@needs_qemu
def test_rows_start_at_the_scenario(runs, scenario, python_sampled):
    """The robot's columns (n = m = p = 2), the time grid t = 0 … duration of the Python
    backend, q(0) = the scenario's q0 and x_d(0) = its trajectory at 0."""
    (columns, rows), _ = runs
    assert columns == log_columns(2, 2, 2) == list(python_sampled.columns)
    np.testing.assert_allclose(rows[:, 0], python_sampled.rows[:, 0], rtol=0, atol=1e-6)
    assert rows[0, 0] == 0 and rows[-1, 0] == pytest.approx(DURATION, abs=1e-6)
    np.testing.assert_allclose(_block(columns, rows, "q", 2)[0], Q0, rtol=1e-7)
    xd0 = scenario.trajectory_function()(0)[0].full().ravel()
    np.testing.assert_allclose(_block(columns, rows, "xd", 2)[0], xd0, rtol=1e-7)


@needs_qemu
def test_qemu_matches_host_float(runs):
    """The M4's τ sequence equals the host float build's up to libm rounding
    (EMBEDDED_TAU_QEMU_HOST_REL, as for the paper's scenario)."""
    (columns, m4), (_, host) = runs
    tau_m4, tau_host = _block(columns, m4, "tau", 2), _block(columns, host, "tau", 2)
    scale = np.max(np.abs(tau_host))
    err = np.max(np.abs(tau_m4 - tau_host))
    assert err <= tol.EMBEDDED_TAU_QEMU_HOST_REL * scale, f"max |Δτ| = {err:.3g} N m of max |τ| = {scale:.3g} N m"


@needs_qemu
def test_qemu_matches_python_double(runs, python_sampled):
    """The firmware's closed loop (float controller) follows the Python sampled loop
    (double): τ within EMBEDDED_TAU_FLOAT_DOUBLE_REL, e1 within EMBEDDED_E1_ABS. (With the
    plant's state in float, the rounding of q ≈ 1.4 rad alone made 7e-6 m of e1.)"""
    (columns, m4), _ = runs
    ref = python_sampled
    tau_ref = _block(ref.columns, ref.rows, "tau", 2)
    err = np.max(np.abs(_block(columns, m4, "tau", 2) - tau_ref))
    assert err <= tol.EMBEDDED_TAU_FLOAT_DOUBLE_REL * np.max(np.abs(tau_ref)), f"max |Δτ| = {err:.3g} N m"
    e1_err = np.max(np.abs(_block(columns, m4, "e1", 2) - _block(ref.columns, ref.rows, "e1", 2)))
    assert e1_err <= tol.EMBEDDED_E1_ABS, f"max |Δe1| = {e1_err:.3g} m"


@needs_qemu
def test_runtime_values_need_no_rebuild(scenario, tmp_path):
    """Other gains and another disturbance gain reach the same firmware (built for the
    scenario's structure) at run time, and give the Python run with those values."""
    changed = scenario.with_params(K2=(40.0, 60.0), init="random", seed=2).with_values(disturbance_gain=0.5)
    assert (
        qemu.firmware(tmp_path / "a", scenario=changed).program
        == qemu.firmware(tmp_path / "b", scenario=scenario).program
    )
    columns, rows = qemu.run_closed_loop_qemu(DURATION, RATE, tmp_path, LOG_PERIOD, scenario=changed)
    config = SimulationConfig(mode="sampled", duration=DURATION, rate=RATE, log_period=LOG_PERIOD)
    ref = simulate(changed, config, quiet=True)
    default = simulate(scenario, config, quiet=True)
    tau, tau_ref = _block(columns, rows, "tau", 2), _block(ref.columns, ref.rows, "tau", 2)
    tau_default = _block(default.columns, default.rows, "tau", 2)
    scale = np.max(np.abs(tau_ref))
    assert np.max(np.abs(tau - tau_ref)) <= tol.EMBEDDED_TAU_FLOAT_DOUBLE_REL * scale
    assert np.max(np.abs(tau - tau_default)) > 100 * tol.EMBEDDED_TAU_FLOAT_DOUBLE_REL * scale


@needs_qemu
def test_cli_simulate_qemu_planar2(tmp_path):
    """``annsym simulate --backend qemu --robot planar2 --mode sampled`` runs the robot's
    default scenario on the emulated M4 and writes its rows, t = 0 … duration."""
    out = tmp_path / "out"
    argv = ["simulate", "--backend", "qemu", "--robot", "planar2", "--n-hidden", "12", "--mode", "sampled"]
    assert annsym_main([*argv, "--duration", "0.02", "--out", str(out), "--no-figures", "--quiet"]) == 0
    columns, rows = read_csv(out / "trajectory.csv")
    assert list(columns) == log_columns(2, 2, 2)
    np.testing.assert_allclose(rows[:, 0], np.arange(21) * 1e-3, rtol=0, atol=1e-6)
    assert np.all(np.isfinite(rows))


@pytest.mark.needs_tool("gcc")
def test_cli_build_for_another_robot(tmp_path, capsys):
    """``annsym build --target host --robot planar2 --n-hidden 12`` compiles the controller of
    that robot (annsym.h sizes, sizeof(annsym_state) of the manifest) and a closed-loop
    program whose rows have the robot's columns."""
    out = tmp_path / "host"
    argv = ["build", "--target", "host", "--robot", "planar2", "--n-hidden", "12", "--out", str(out)]
    assert annsym_main(argv) == 0
    assert "for planar2 (n = 2, m = 2, p = 2), N_h = 12" in capsys.readouterr().out
    header = (out / "include" / "annsym.h").read_text()
    for name, value in (("N", 2), ("M", 2), ("P", 2), ("NH", 12)):
        assert f"#define ANNSYM_{name} {value} " in header
    proc = subprocess.run(
        [str(out / "closed_loop"), "3", "2", "1", "39800000", "3f800000"], capture_output=True, text=True, timeout=60
    )
    rows = [line.split()[1:] for line in proc.stdout.splitlines() if line.startswith("R ")]
    assert proc.returncode == 0 and len(rows) == 3 and {len(r) for r in rows} == {len(log_columns(2, 2, 2))}
