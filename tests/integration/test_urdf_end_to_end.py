"""URDF arms end to end (issue: your arm, not only the PUMA): a 7-joint arm (Franka Panda, from
example-robot-data) and a SCARA with a prismatic joint (tests/data/robots/scara.urdf), each with
the defaults derived from its model, through the Python sampled loop and the generated C."""

from __future__ import annotations

import numpy as np
import pytest

from annsym.robots import load_robot
from annsym.scenario import Scenario
from codegen.host import run_closed_loop_c, scenario_tree
from sim.simulate import SimulationConfig, simulate
from tests.arms import ARMS, urdf_path
from tests.integration.test_codegen_compile import FORBIDDEN, MATH_DOUBLE, MATH_FLOAT, MEMORY, PIC_FLAGS, nm
from tests.tolerances import CODEGEN_CLOSED_LOOP_REL

#: simulated time [s]; the tracking criterion is read over t ≥ SETTLE
DURATION, SETTLE = 2.0, 1.0
#: tracked: after the transient the error is below this fraction of the initial offset
TRACKED_FRACTION = 0.25


@pytest.fixture(scope="module", params=["panda", "scara"])
def arm(request, tmp_path_factory):
    """(name, scenario, Python result, C columns and rows) of one arm, 2 s sampled."""
    name = request.param
    desc = load_robot(urdf_path(name), tip=ARMS[name][1]).description
    scenario = Scenario(robot=desc)
    py = simulate(scenario, SimulationConfig(mode="sampled", duration=DURATION), quiet=True)
    workdir = tmp_path_factory.mktemp(f"e2e_{name}")
    cols, rows = run_closed_loop_c(DURATION, scenario.sample_rate, "double", workdir, 1e-3, scenario=scenario)
    return name, scenario, py, cols, rows


@pytest.mark.needs_tool("gcc")
def test_c_equals_python_on_the_same_stamps(arm):
    """The generated C (double) gives the Python sampled loop's τ ≤ CODEGEN_CLOSED_LOOP_REL
    relative per joint, on the same time stamps t = 0 … 2 s (SPEC §7, §8)."""
    _, _, py, cols, rows = arm
    assert cols == py.columns and rows.shape == py.rows.shape
    np.testing.assert_array_equal(rows[:, 0], py.rows[:, 0])
    idx = [cols.index(c) for c in cols if c.startswith("tau_")]
    scale = np.max(np.abs(py.rows[:, idx]), axis=0)
    assert np.all(np.max(np.abs(rows[:, idx] - py.rows[:, idx]), axis=0) <= CODEGEN_CLOSED_LOOP_REL * scale)


def test_default_trajectory_is_tracked(arm):
    """With the derived defaults the arm tracks its default trajectory: after the first second
    max |e1| is below a quarter of the initial offset ‖e1(0)‖ (the paper's PUMA: 4.4 mm of 87 mm)."""
    name, scenario, py, _, _ = arm
    e1 = py.block("e1")
    late = py.column("t") >= SETTLE
    assert "trajectory" in scenario.derived and "K2" in scenario.derived
    assert np.max(np.abs(e1[late])) <= TRACKED_FRACTION * np.linalg.norm(e1[0]), name


@pytest.mark.needs_tool("gcc")
def test_generated_c_compiles_strict_and_passes_nm(arm, tmp_path):
    """The arm's controller builds compile under -std=c99 -pedantic -Wall -Wextra -Werror and
    export only annsym_-prefixed symbols, no heap, no stdio; float builds call no double libm."""
    from codegen.compile import compile_object
    from codegen.generator import TREE_BUILDS

    _, scenario, _, _, _ = arm
    tree = scenario_tree(scenario)
    for variant, precision in TREE_BUILDS:
        build = tree / f"{variant}_{precision}"
        extra = ("-Wdouble-promotion", "-Wfloat-conversion") if precision == "float" else ()
        for src in ("annsym.c", "annsym_controller_casadi.c"):
            obj = compile_object(build / src, tmp_path / build.name, [build], (*PIC_FLAGS, *extra))
            undefined = {sym for kind, sym in nm(obj, "-u") if kind == "U"}
            assert not {s for s in undefined if FORBIDDEN.match(s)}
            stages = {s for s in undefined if s.startswith("annsym_ctl_")}
            assert undefined - stages <= MATH_DOUBLE | MATH_FLOAT | MEMORY
            if precision == "float":
                assert not undefined & MATH_DOUBLE
            globals_ = [sym for kind, sym in nm(obj, "--defined-only") if kind.isupper()]
            assert globals_ and all(sym.startswith("annsym_") for sym in globals_)


@pytest.mark.needs_tool("gcc")
def test_one_uncertain_parameter_compiles_and_runs(tmp_path):
    """A robot with p = 1 (one uncertain length, as example-robot-data's double pendulum has):
    φ_lo, φ_hi stay arrays of ANNSYM_P entries in annsym.h (they were declared scalars, and
    annsym.c, which indexes them, did not compile), and the C closed loop gives the Python
    sampled loop's τ ≤ CODEGEN_CLOSED_LOOP_REL."""
    desc = load_robot(urdf_path("scara"), tip="tool0", uncertain="elbow.origin.x").description
    scenario = Scenario(robot=desc)
    assert desc.p == 1
    header = (scenario_tree(scenario) / "speed_double" / "annsym.h").read_text()
    assert "phi_lo[ANNSYM_P]" in header or "phi_lo[1]" in header
    py = simulate(scenario, SimulationConfig(mode="sampled", duration=0.2), quiet=True)
    cols, rows = run_closed_loop_c(0.2, scenario.sample_rate, "double", tmp_path, 1e-3, scenario=scenario)
    idx = [cols.index(c) for c in cols if c.startswith("tau_")]
    scale = np.max(np.abs(py.rows[:, idx]), axis=0)
    assert np.all(np.max(np.abs(rows[:, idx] - py.rows[:, idx]), axis=0) <= CODEGEN_CLOSED_LOOP_REL * scale)
