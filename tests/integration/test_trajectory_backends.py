"""A CSV trajectory on every backend (issue: trajectories on every backend): the generated C and
the Cortex-M4F firmware evaluate the same B-spline Function as the Python loop."""

from __future__ import annotations

import numpy as np
import pytest

from annsym.scenario import Scenario
from annsym.trajectory import PAPER_LINE
from codegen.host import run_closed_loop_c
from sim.simulate import SimulationConfig, simulate
from tests.tolerances import CODEGEN_CLOSED_LOOP_REL, EMBEDDED_TAU_FLOAT_DOUBLE_REL

DURATION = 0.2  # [s]


@pytest.fixture(scope="module")
def csv_scenario(tmp_path_factory):
    """The paper's scenario with its line given as 51 CSV samples over 10 s (positions only)."""
    t = np.linspace(0.0, 10.0, 51)
    xd = np.array([np.ravel(np.array(PAPER_LINE.function()(tk)[0])) for tk in t])
    path = tmp_path_factory.mktemp("csv") / "line.csv"
    rows = "\n".join(",".join(repr(float(v)) for v in r) for r in np.column_stack([t, xd]))
    path.write_text("t,xd_1,xd_2,xd_3\n" + rows + "\n")
    return Scenario(trajectory=str(path))


@pytest.fixture(scope="module")
def python_run(csv_scenario):
    return simulate(csv_scenario, SimulationConfig(mode="sampled", duration=DURATION), quiet=True)


def _tau(columns, rows):
    return rows[:, [columns.index(f"tau_{k + 1}") for k in range(3)]]


@pytest.mark.needs_tool("gcc")
def test_csv_trajectory_in_c_equals_python(csv_scenario, python_run, tmp_path):
    """The generated C (double) with the CSV trajectory exported by CasADi gives the Python
    loop's x_d and τ (≤ CODEGEN_CLOSED_LOOP_REL relative) on the same stamps."""
    cols, rows = run_closed_loop_c(DURATION, 4000.0, "double", tmp_path, 1e-3, scenario=csv_scenario)
    ref = python_run.rows
    assert rows.shape == ref.shape
    for name in ("xd", "tau"):
        idx = [cols.index(f"{name}_{k + 1}") for k in range(3)]
        scale = np.max(np.abs(ref[:, idx]), axis=0)
        assert np.all(np.max(np.abs(rows[:, idx] - ref[:, idx]), axis=0) <= CODEGEN_CLOSED_LOOP_REL * scale), name


@pytest.mark.needs_tool("arm-none-eabi-gcc")
@pytest.mark.needs_tool("qemu-system-arm")
def test_csv_trajectory_on_the_cortex_m4(csv_scenario, python_run, tmp_path):
    """The firmware (float controller and plant functions) with the CSV trajectory tracks the
    Python double loop: τ within EMBEDDED_TAU_FLOAT_DOUBLE_REL of max |τ|."""
    from codegen.qemu import run_closed_loop_qemu

    cols, rows = run_closed_loop_qemu(DURATION, 4000.0, tmp_path, 1e-3, scenario=csv_scenario)
    ref = _tau(python_run.columns, python_run.rows)
    got = _tau(cols, rows)
    assert got.shape == ref.shape
    assert np.max(np.abs(got - ref)) <= EMBEDDED_TAU_FLOAT_DOUBLE_REL * np.max(np.abs(ref))
