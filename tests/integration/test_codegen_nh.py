"""The generated C for any N_h ≥ 1 and any arm: annsym.c blocks rows of V̂1 four at a time (the
hidden layer) and sixteen at a time (the update), neurons two at a time, and emits remainder
code where N_h is not a multiple of the block; Ŵ1's rows are the arm's n joints. For N_h that
are not multiples of 4 (1, 2, 3, 5, 13, 18 on the PUMA 560, 10 on the planar two-link arm with
n = m = p = 2, 7 on a seven-joint DH arm with n = 7, m = 3, p = 4) and one that is (8), both
variants: the C closed loop equals the Python sampled closed loop bit for bit, and
every build compiles strict (gcc and clang), MCU-clean and (float) single precision only, and
the example runs clean under AddressSanitizer and UBSan."""

from __future__ import annotations

import json
import math
import shutil
import subprocess
from functools import cache
from pathlib import Path

import numpy as np
import pytest

from annsym.closed_loop import Timing, log_columns
from annsym.params import ControllerParams
from annsym.robots import PLANAR2, PUMA560
from annsym.robots.description import DHLink, JointDrive, LinkInertia, RobotDescription
from annsym.scenario import Scenario
from codegen.compile import STRICT_FLAGS, build_example, compile_object
from codegen.generator import TREE_BUILDS
from codegen.host import plant_substeps, run_closed_loop_c, scenario_tree
from sim.simulate import build_loop, pack_initial_state, pack_params
from tests.integration.test_codegen_compile import DOUBLE_OPS, FORBIDDEN, MATH_DOUBLE, MATH_FLOAT, MEMORY, PIC_FLAGS, nm
from tests.tolerances import CODEGEN_BITWISE_ABS, CODEGEN_CLOSED_LOOP_REL, CODEGEN_FLOAT_E1_ABS, TRACE_ON_BOUND_REL

RATE = ControllerParams().sample_rate
#: one log row per sample: every τ the C computes is compared
LOG_PERIOD = 1.0 / RATE
DURATION = 0.2  # [s]: 800 samples

_H = math.pi / 2
#: A seven-joint arm (the DH layout of a KUKA LBR iiwa: offsets d1, d3, d5, d7 along alternating
#: ±π/2 twists, the uncertain φ_J) with point masses at the elbow, the wrist and the flange (frames
#: 3, 5, 7), so that its plant stays small C; motor inertias make M(q) positive definite. Invented
#: test data, not a product.
ARM7 = RobotDescription(
    name="arm7-test",
    dh=(
        DHLink(d="d1", alpha=-_H),
        DHLink(alpha=_H),
        DHLink(d="d3", alpha=_H),
        DHLink(alpha=-_H),
        DHLink(d="d5", alpha=-_H),
        DHLink(alpha=_H),
        DHLink(d="d7"),
    ),
    links=tuple(LinkInertia(mass, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0)) for mass in (0.0, 0.0, 4.0, 0.0, 3.0, 0.0, 0.5)),
    drives=tuple(JointDrive(1e-4, g, 1e-3, 0.05, -0.05) for g in (100.0, 100.0, 100.0, 100.0, 80.0, 80.0, 80.0)),
    n_actuated=7,
    phi_names=("d1", "d3", "d5", "d7"),
    phi_true=(0.34, 0.4, 0.4, 0.126),
    phi_lo=(0.2, 0.2, 0.2, 0.05),
    phi_hi=(0.5, 0.6, 0.6, 0.2),
    phi0=(0.3, 0.35, 0.35, 0.1),
    joint_ranges=((-2.9, 2.9), (-2.0, 2.0), (-2.9, 2.9), (-2.0, 2.0), (-2.9, 2.9), (-2.0, 2.0), (-3.0, 3.0)),
    reference="test arm, invented data",
)
#: elbow and wrist bent: away from the singularities of the stretched arm at q = 0
ARM7_Q0 = (0.0, 0.6, 0.0, -1.2, 0.0, 0.8, 0.0)

#: N_h of the PUMA runs: 1, 2, 3 (no full block of 4 rows), 5 and 13 (blocks and a remainder
#: of 1; N_h odd: the last neuron after the pairs), 8, a multiple of 4 other than the paper's
#: 60, and 18 (the update of V̂1 in two blocks of rows, 16 and a last one of 2, shorter than
#: the 4 lanes of the column sums of squares); the other arms add remainders 2 (N_h = 10,
#: even) and 3 (N_h = 7)
PUMA_NH = (1, 2, 3, 5, 13, 8, 18)
ROBOTS = {"puma560": (PUMA560, None), "planar2": (PLANAR2, None), "arm7": (ARM7, ARM7_Q0)}
#: (robot, N_h) of every generated tree of this module
OTHER_ARMS = [("planar2", 10), ("arm7", 7)]
TREES = [("puma560", nh) for nh in PUMA_NH] + OTHER_ARMS
VARIANTS = ("speed", "size")
#: signals the C example and the Python loop compute the same way: compared for equality
EXACT = ("t", "x", "xd", "e1", "q", "qd", "tau", "e2", "phi_hat")
#: the norms, summed by the example in its own order
NORMS = ("e1_norm", "e2_norm", "W_norm", "V_norm", "trace_W", "trace_V")


@cache
def scenario(robot: str, n_hidden: int, **values: float) -> Scenario:
    """The robot's scenario with N_h = ``n_hidden`` and a seeded random V̂1(0) (distinct
    neurons: with the paper's zero V̂1(0) every row of V̂1 is the same, and rows computed in the
    wrong place would go unseen); ``values``: further parameters."""
    desc, q0 = ROBOTS[robot]
    params = ControllerParams.for_robot(desc, N_h=n_hidden, init="random", seed=7, **values)
    return Scenario(robot=desc, params=params, q0=q0)


@cache
def python_rows(sc: Scenario, duration: float = DURATION) -> np.ndarray:
    """The Python sampled closed loop (ClosedLoop, the staged controller_step evaluated by
    CasADi) at the C example's discretisation, one row per LOG_PERIOD."""
    Ts = 1.0 / RATE
    timing = Timing("sampled", Ts, plant_substeps(RATE), round(LOG_PERIOD / Ts))
    _, rows = build_loop(sc, timing).rollout(round(duration / LOG_PERIOD) + 1)(pack_initial_state(sc), pack_params(sc))
    return np.array(rows).T


@pytest.fixture(scope="module")
def workdir(tmp_path_factory):
    if shutil.which("gcc") is None:
        pytest.skip("gcc not found; install with: apt-get install -y gcc")
    return tmp_path_factory.mktemp("codegen_nh")


def _index(cols: list[str], names: tuple[str, ...]) -> list[int]:
    return [k for k, c in enumerate(cols) if c in names or (c.rsplit("_", 1)[0] in names and c[-1].isdigit())]


def assert_c_equals_python(sc: Scenario, workdir: Path, variant: str, duration: float = DURATION) -> np.ndarray:
    """The C closed loop (double) of ``sc`` against python_rows: every signal equal (difference
    ≤ CODEGEN_BITWISE_ABS = 0), the norms ≤ CODEGEN_CLOSED_LOOP_REL relative; returns the C rows."""
    cols, c_rows = run_closed_loop_c(duration, RATE, "double", workdir, LOG_PERIOD, scenario=sc, variant=variant)
    py_rows = python_rows(sc, duration)
    desc = sc.robot
    assert cols == log_columns(desc.n, desc.m, desc.p)
    assert c_rows.shape == py_rows.shape == (round(duration / LOG_PERIOD) + 1, len(cols))
    exact = _index(cols, EXACT)
    assert len(exact) == 1 + 3 * desc.m + 4 * desc.n + desc.p
    diff = np.abs(c_rows[:, exact] - py_rows[:, exact])
    assert np.all(np.isfinite(c_rows)) and np.max(diff) <= CODEGEN_BITWISE_ABS, {
        cols[k]: d for k, d in zip(exact, diff.max(0), strict=True) if d
    }
    for k in _index(cols, NORMS):
        np.testing.assert_allclose(c_rows[:, k], py_rows[:, k], rtol=CODEGEN_CLOSED_LOOP_REL, atol=0, err_msg=cols[k])
    return c_rows


@pytest.mark.needs_tool("gcc")
@pytest.mark.parametrize("variant", VARIANTS)
@pytest.mark.parametrize("n_hidden", PUMA_NH)
def test_c_equals_python_for_any_nh(workdir, n_hidden, variant):
    """SPEC §4–§7 with N_h ∈ PUMA_NH on the paper's PUMA 560: the generated C closed loop
    (double) equals the Python sampled closed loop bit for bit — τ (18), e1 (13), e2, q, q̇ and
    φ̂ (25) at every sample, so the blocked and remainder rows of a = V̂1 Z̄1 (6), the pass over
    Ŵ1's columns (9) and the rank-one updates of (26)–(27) compute the Python stages'
    operations in their order — and the traces of (29) agree ≤ CODEGEN_CLOSED_LOOP_REL."""
    rows = assert_c_equals_python(scenario("puma560", n_hidden), workdir, variant)
    assert rows[-1, -1] > 0  # V̂1 ≠ 0 (random start)


@pytest.mark.needs_tool("gcc")
@pytest.mark.parametrize("variant", VARIANTS)
def test_c_equals_python_with_projection_any_nh(workdir, variant):
    """N_h = 13 with bounds W_m, V_m so small that the projection of (26)–(27) acts within the
    run (V̂1(0) random, within (29b)): the C computes both traces of (29) itself and updates
    with α ≠ 1, in the blocked loops and their remainders; every signal equals the Python
    closed loop bit for bit and both traces end on their bounds."""
    sc = scenario("puma560", 13, W_m=1e-2, V_m=1e-3, init_scale=0.01)
    rows = assert_c_equals_python(sc, workdir, variant)
    cols = log_columns(3, 3, 4)
    for name, bound in (("trace_W", sc.params.W_m), ("trace_V", sc.params.V_m)):
        trace = rows[:, cols.index(name)]
        assert np.all(trace <= bound * (1 + TRACE_ON_BOUND_REL)) and trace[-1] > 0.999 * bound, name


@pytest.mark.needs_tool("gcc")
@pytest.mark.parametrize("variant", VARIANTS)
@pytest.mark.parametrize(("robot", "n_hidden"), OTHER_ARMS)
def test_other_arms_c_equal_python(workdir, robot, n_hidden, variant):
    """SPEC §8 through the same templates: the planar arm (n = m = p = 2, N_h = 10) and the
    seven-joint arm (n = 7 > m = 3, p = 4, N_z = 20, N_h = 7), each with its derived
    trajectory and disturbance: the C closed loop (double) equals the Python sampled closed loop
    bit for bit (Ŵ1's n rows written out in the pass over its columns and its rank-one update)."""
    assert_c_equals_python(scenario(robot, n_hidden), workdir, variant)


@pytest.mark.needs_tool("gcc")
@pytest.mark.parametrize("variant", VARIANTS)
def test_float_tracks_double_any_nh(workdir, variant):
    """The single-precision builds for N_h = 13 run the same loops: their closed loop tracks the
    double one, e1 within CODEGEN_FLOAT_E1_ABS [m] at every sample."""
    sc = scenario("puma560", 13)
    cols, d = run_closed_loop_c(DURATION, RATE, "double", workdir, LOG_PERIOD, scenario=sc, variant=variant)
    _, f = run_closed_loop_c(DURATION, RATE, "float", workdir, LOG_PERIOD, scenario=sc, variant=variant)
    idx = _index(cols, ("e1",))
    assert d.shape == f.shape and np.max(np.abs(f[:, idx] - d[:, idx])) <= CODEGEN_FLOAT_E1_ABS


@pytest.fixture(scope="module")
def objects(workdir):
    """(robot, N_h) -> {(build, file): object} of annsym.c and annsym_controller_casadi.c of
    every build of the tree, compiled with -std=c99 -pedantic -Wall -Wextra -Werror -O2 -fPIC
    (float builds also -Wdouble-promotion -Wfloat-conversion)."""
    out = {}
    for robot, n_hidden in TREES:
        tree = scenario_tree(scenario(robot, n_hidden))
        objs = {}
        for variant, precision in TREE_BUILDS:
            build = f"{variant}_{precision}"
            extra = ("-Wdouble-promotion", "-Wfloat-conversion") if precision == "float" else ()
            flags = (*PIC_FLAGS, *extra)
            ctl = tree / build
            objs[(build, "annsym.c")] = compile_object(ctl / "annsym.c", workdir / "obj" / build, [ctl], flags)
            # CasADi's stages include nothing of the build and do not depend on N_h: one object
            # per arm (compile_object reuses it by content)
            src = ctl / "annsym_controller_casadi.c"
            objs[(build, src.name)] = compile_object(src, workdir / "obj" / build, [], flags)
        out[(robot, n_hidden)] = objs
    return out


@pytest.mark.needs_tool("gcc")
@pytest.mark.parametrize(("robot", "n_hidden"), TREES)
def test_builds_compile_strict_and_mcu_clean(objects, robot, n_hidden):
    """Every build of every tree compiles under the strict flags (the objects fixture); nm: no
    heap, no stdio, only <math.h> and memory functions undefined, every defined global
    prefixed annsym_, no writable data; float builds call no double function and contain no
    double-precision SSE arithmetic or conversion, and do call expf and tanhf."""
    for (build, name), obj in objects[(robot, n_hidden)].items():
        undefined = {sym for kind, sym in nm(obj, "-u") if kind == "U"}
        assert not {s for s in undefined if FORBIDDEN.match(s)}, (build, name, undefined)
        stages = {s for s in undefined if s.startswith("annsym_ctl_")}
        assert undefined - stages <= MATH_DOUBLE | MATH_FLOAT | MEMORY, (build, name, undefined - stages)
        defined = nm(obj, "--defined-only")
        globals_ = [sym for kind, sym in defined if kind.isupper()]
        assert globals_ and all(sym.startswith("annsym_") for sym in globals_), (build, name, globals_)
        assert [(kind, sym) for kind, sym in defined if kind in "DdBbCGgSs"] == [], (build, name)
        if build.endswith("_float"):
            assert not (undefined & MATH_DOUBLE), (build, name, undefined & MATH_DOUBLE)
            asm = subprocess.run(["objdump", "-d", str(obj)], capture_output=True, text=True, check=True).stdout
            assert not DOUBLE_OPS.findall(asm), (build, name, sorted(set(DOUBLE_OPS.findall(asm))))
    for variant in VARIANTS:
        called = set()
        for name in ("annsym.c", "annsym_controller_casadi.c"):
            called |= {sym for _, sym in nm(objects[(robot, n_hidden)][(f"{variant}_float", name)], "-u")}
        assert {"expf", "tanhf"} <= called


@pytest.mark.needs_tool("clang")
@pytest.mark.parametrize(("robot", "n_hidden"), TREES)
def test_annsym_c_compiles_with_clang(workdir, robot, n_hidden):
    """annsym.c of every build is portable C99: clang with the strict flags (float builds also
    -Wdouble-promotion -Wfloat-conversion) accepts the remainder code of each N_h and arm."""
    tree = scenario_tree(scenario(robot, n_hidden))
    for variant, precision in TREE_BUILDS:
        src = tree / f"{variant}_{precision}" / "annsym.c"
        extra = ["-Wdouble-promotion", "-Wfloat-conversion"] if precision == "float" else []
        obj = workdir / "clang" / f"{robot}_{n_hidden}_{variant}_{precision}.o"
        obj.parent.mkdir(parents=True, exist_ok=True)
        cmd = ["clang", *STRICT_FLAGS, *extra, "-O2", f"-I{src.parent}", "-c", str(src), "-o", str(obj)]
        proc = subprocess.run(cmd, capture_output=True, text=True, check=False)
        assert proc.returncode == 0, proc.stderr


@pytest.mark.needs_tool("gcc")
@pytest.mark.parametrize(("robot", "n_hidden", "build"), [("planar2", 10, "speed_double"), ("arm7", 7, "size_float")])
def test_example_runs_clean_under_sanitizers_any_nh(workdir, robot, n_hidden, build):
    """The closed-loop example of N_h = 10 (remainder 2) and N_h = 7 (remainder 3, odd) built
    with -fsanitize=address,undefined runs 0.05 s without a report (any report aborts), one row
    per default log period of its tree (1 ms, rounded to whole samples of the tree's rate)."""
    san = ["-fsanitize=address,undefined", "-fno-sanitize-recover=all", "-fno-omit-frame-pointer"]
    tree = scenario_tree(scenario(robot, n_hidden))
    exe = build_example(tree, build, workdir / "san", [*STRICT_FLAGS, "-O1", "-g", *san], ["-O1", *san])
    proc = subprocess.run([str(exe), "--duration", "0.05"], capture_output=True, text=True, check=False)
    assert proc.returncode == 0, proc.stderr[-4000:]
    assert "runtime error" not in proc.stderr and "AddressSanitizer" not in proc.stderr
    period = json.loads((tree / "manifest.json").read_text())["scenario"]["log_period"]
    assert len(proc.stdout.splitlines()) == 1 + round(0.05 / period) + 1
