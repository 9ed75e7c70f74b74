"""Issue 17, part 3: failure paths that ended in a traceback or a wrong verdict.

The command lines of this part are cases of the hostile corpus ``tests/data/hostile/cases.toml``,
run by ``tests/integration/test_hostile_corpus.py``; here are the checks a command line cannot
express: a read-only cache, the compiler's message, ``--debug``'s traceback, the rules shared by
DH files and URDFs, the Python API's documented ValueError naming the field, and the compile
cache keying a trajectory on its Function, not on its repr.
"""

from __future__ import annotations

import dataclasses
import importlib.util
import os
import subprocess
import sys
import warnings
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

import annsym
from annsym.robots import PLANAR2, PUMA560
from annsym.robots.common import check_phi_box, inertia_note
from annsym.robots.description import JointDrive, LinkInertia
from annsym.scenario import Scenario, ScenarioError
from annsym.verify import _rel, check_gravity_fd, workspace_samples
from tests.cli_checks import assert_one_error_line

ROOT = Path(__file__).resolve().parents[2]
HOSTILE = ROOT / "tests" / "data" / "hostile"
#: seconds one command may take (a refused one takes about 2 s)
TIMEOUT = 300


def run_cli(args: list[str], env: dict[str, str] | None = None) -> subprocess.CompletedProcess[str]:
    """``python -m annsym.cli ARGS`` from the project root, with ``env`` over the environment."""
    full = os.environ | {"PYTHONPATH": str(ROOT)} | (env or {})
    return subprocess.run(
        [sys.executable, "-m", "annsym.cli", *args],
        env=full,
        capture_output=True,
        text=True,
        timeout=TIMEOUT,
        cwd=ROOT,
        check=False,
    )


# --- 3a: the compiler -------------------------------------------------------------------------


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes into a read-only folder")
def test_read_only_cache_is_one_line(tmp_path: Path) -> None:
    """An existing ANNSYM_CACHE that cannot be written: one line, no traceback (3a)."""
    cache = tmp_path / "cache"
    cache.mkdir()
    cache.chmod(0o555)
    try:
        args = ["simulate", "--robot", "planar2", "--duration", "0.05", "--quiet", "--no-figures"]
        proc = run_cli([*args, "--out", str(tmp_path / "out")], {"ANNSYM_CACHE": str(cache)})
        assert_one_error_line(proc)
    finally:
        cache.chmod(0o755)


def test_compiler_failure_names_the_compiler_the_file_and_the_first_error() -> None:
    """The first line of a failed compile names the compiler, the source and the first line
    that reports an error (a full disk, a read-only cache); the rest follows for --debug (3a)."""
    from codegen.compile import compiler_failure

    output = "In file included from x.c:1:\n/usr/bin/ld: cannot open output file /c/l.so: Permission denied\n"
    message = compiler_failure(["/usr/bin/gcc", "-O2", "/src/rollout.c", "-o", "/c/l.so"], 1, output)
    head, *rest = message.splitlines()
    assert (
        head
        == "/usr/bin/gcc failed on rollout.c (exit 1): /usr/bin/ld: cannot open output file /c/l.so: Permission denied"
    )
    assert "command: /usr/bin/gcc -O2 /src/rollout.c -o /c/l.so" in rest
    assert (
        compiler_failure(["/bin/false", "x.c"], 1, "").splitlines()[0] == "/bin/false failed on x.c (exit 1): no output"
    )


def test_debug_after_the_command_shows_the_traceback(tmp_path: Path) -> None:
    """``annsym verify ... --debug`` is accepted after the command, as before it (3h): the
    error then shows its traceback instead of "unrecognized arguments"."""
    for args in (
        ["verify", "--robot", str(tmp_path / "nope.toml"), "--debug"],
        ["--debug", "verify", "--robot", str(tmp_path / "nope.toml")],
    ):
        proc = run_cli(args)
        assert proc.returncode != 0
        assert "unrecognized arguments" not in proc.stderr
        assert "Traceback" in proc.stderr and "no such file" in proc.stderr


# --- 3b, 3f, 3g: robot data, one rule each --------------------------------------------------


def test_zero_gear_ratio_and_empty_box_are_one_rule_for_both_forms() -> None:
    """The DH file and the URDF path share the drive rule and the box rule (3g): JointDrive
    refuses G = 0, check_phi_box an empty box, whoever builds the description."""
    with pytest.raises(ValueError, match="gear_ratio must not be 0"):
        JointDrive(gear_ratio=0.0)
    with pytest.raises(ValueError, match=r"'d' \(phi\[0\]\): its box \[0, 0\] is empty"):
        check_phi_box("arm", ("d",), (0.0,), (0.0,))
    urdf = run_cli(["verify", "--robot", str(HOSTILE / "arm3.urdf"), "--tip", "tool", "--uncertain", "elbow.origin.y"])
    dh = run_cli(["verify", "--robot", str(HOSTILE / "empty_box_dh.toml")])
    clause = "box [0, 0] is empty (needs lo < hi)"
    assert clause in assert_one_error_line(urdf) and clause in assert_one_error_line(dh)


def test_triangle_inequality_refused_unless_published() -> None:
    """An inertia no rigid body has is refused naming it (3f); the PUMA's published links 1 and
    3 (Corke & Armstrong-Helouvry 1994) are kept as published, and one note says so."""
    with pytest.raises(ValueError, match="triangle inequality"):
        LinkInertia(1.0, (0.0, 0.0, 0.0), (0.066, 0.086, 0.0125))
    kept = LinkInertia(1.0, (0.0, 0.0, 0.0), (0.066, 0.086, 0.0125), published="a book")
    assert kept.published == "a book"
    note = inertia_note(PUMA560)
    assert "link(s) 1, 3 of puma560" in note and "Corke" in note
    assert inertia_note(PLANAR2) == ""


@pytest.mark.skipif(importlib.util.find_spec("mujoco") is None, reason="mujoco not installed")
def test_mujoco_plant_says_once_that_the_puma_inertia_is_published(tmp_path: Path) -> None:
    """``--plant mujoco`` on the PUMA notes its published inertias on one stderr line (3f)."""
    args = ["simulate", "--mode", "sampled", "--plant", "mujoco", "--duration", "0.002", "--no-figures"]
    proc = run_cli([*args, "--out", str(tmp_path / "out")])
    assert proc.returncode == 0, proc.stderr
    notes = [ln for ln in proc.stderr.splitlines() if "triangle inequality" in ln]
    assert len(notes) == 1 and "kept as published" in notes[0], proc.stderr


def test_verify_compares_absolutely_where_the_reference_is_zero() -> None:
    """G ≡ 0 (an arm that gravity does not load) passes "G vs FD of P" without a 0/0 and
    without a RuntimeWarning (3c); a relative error is unchanged elsewhere."""
    robot = annsym.load_robot(HOSTILE / "zero_gravity_dh.toml")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        result = check_gravity_fd(robot, workspace_samples(robot, 50, 1))
    assert result.passed and result.max_error == 0.0 and "absolutely" in result.note
    assert _rel(np.array([1e-3]), np.zeros(1)) == 1e-3
    assert _rel(np.array([1e-3]), np.array([2.0])) == 5e-4


# --- 3j: the Python API raises the documented ValueError naming the field -------------------


@pytest.mark.parametrize(
    ("call", "field"),
    [
        (lambda: annsym.load_robot(None), "source"),
        (lambda: annsym.load_robot(HOSTILE / "arm3.urdf", tip="tool", uncertain=5), "uncertain"),
        (lambda: annsym.load_robot("puma560", uncertain=5), "uncertain"),
        (lambda: annsym.load_robot(HOSTILE / "arm3.urdf", tip="tool", phi_margin="0.5"), "phi_margin"),
        (lambda: annsym.SimulationConfig(rate="4000"), "rate"),
        (lambda: annsym.SimulationConfig(duration=True), "duration"),
        (lambda: annsym.simulate("puma560", None), "scenario"),
        (lambda: annsym.simulate(None, "sampled"), "config"),
        (lambda: Scenario(trajectory=5), "trajectory"),
    ],
    ids=[
        "load_robot-None",
        "load_robot-uncertain-urdf",
        "load_robot-uncertain-builtin",
        "load_robot-phi_margin",
        "SimulationConfig-rate",
        "SimulationConfig-duration",
        "simulate-scenario",
        "simulate-config",
        "Scenario-trajectory",
    ],
)
def test_api_raises_value_error_naming_the_field(call, field: str) -> None:
    """A value of the wrong type is the documented ValueError, its message starting with the
    field's name, never a TypeError or AttributeError from deeper down (3j)."""
    with pytest.raises(ValueError) as info:
        call()
    assert str(info.value).startswith(f"{field}: "), str(info.value)


# --- 3k: the compile cache keys on content, never on a repr ---------------------------------


class Wave:
    """A user's trajectory whose repr leaves out its amplitude ``a`` [m] (the issue's case)."""

    m = 2

    def __init__(self, a: float) -> None:
        self.a = a

    def __repr__(self) -> str:
        return "Wave()"

    def function(self) -> ca.Function:
        t = ca.SX.sym("t")
        x = ca.vertcat(1.2 + self.a * ca.sin(t), 0.6 + 0 * t)
        v = ca.jacobian(x, t)
        return ca.Function("wave", [t], [x, v, ca.jacobian(v, t)], ["t"], ["xd", "xd_dot", "xd_ddot"])


def test_trajectory_key_is_the_serialized_function() -> None:
    """Two trajectories with equal repr and different Functions key differently; equal
    Functions key equally; what the cache cannot key is refused (3k)."""
    a, b = (Scenario(robot=PLANAR2, trajectory=Wave(amp)) for amp in (0.05, 0.02))
    assert repr(a.trajectory) == repr(b.trajectory)
    assert a.structure()["trajectory"] != b.structure()["trajectory"]
    assert Scenario(robot=PLANAR2, trajectory=Wave(0.05)).structure() == a.structure()
    # annsym's own trajectories keep their repr (no Function is built for the key)
    assert Scenario().structure()["trajectory"] == repr(Scenario().trajectory)

    class NotAFunction(Wave):
        def function(self) -> str:  # type: ignore[override]
            return "wave"

    with pytest.raises(ScenarioError, match=r"trajectory: \.function\(\) must return a casadi\.Function"):
        Scenario(robot=PLANAR2, trajectory=NotAFunction(0.05))


def test_robot_of_another_type_is_keyed_on_its_model() -> None:
    """A description of a type that is not annsym's own (here a subclass whose repr hides its
    data) is keyed on its serialized model Functions, not on its repr (3k); a description
    without kinematics is refused naming ``robot``."""

    class Hidden(type(PLANAR2)):
        def __repr__(self) -> str:
            return "Hidden()"

    heavy = dataclasses.replace(PLANAR2, links=(PLANAR2.links[0], dataclasses.replace(PLANAR2.links[1], mass=3.0)))
    light, heavy = (Hidden(**{f.name: getattr(d, f.name) for f in dataclasses.fields(d)}) for d in (PLANAR2, heavy))
    assert repr(light) == repr(heavy)
    keys = [Scenario(robot=d).structure()["robot_digest"] for d in (light, heavy)]
    assert keys[0] != keys[1]

    class Bare:
        def __getattr__(self, name: str) -> object:
            return getattr(PLANAR2, name)

    with pytest.raises(ScenarioError, match="robot: no kinematics registered for Bare"):
        Scenario(robot=Bare())


def test_registry_keys_on_the_trajectory_function() -> None:
    """The in-process registry of Functions is keyed on the trajectory's Function too: two
    objects that compare equal (and are unhashable) but build different references get their
    own (3k)."""
    from annsym.registry import registry

    class Loose(Wave):
        def __eq__(self, other: object) -> bool:
            return isinstance(other, Loose)

    refs = [registry(Scenario(robot=PLANAR2, trajectory=Loose(a))).reference["trajectory"] for a in (0.05, 0.02)]
    xd = [float(ref(1.0)[0][0]) for ref in refs]
    np.testing.assert_allclose(xd, [1.2 + a * np.sin(1.0) for a in (0.05, 0.02)], rtol=0, atol=1e-15)


def test_equal_repr_trajectories_run_their_own_reference() -> None:
    """The issue's run: A = 0.05 then A = 0.02 with equal reprs; the second run logs its own
    reference, not the first's cached one (3k)."""
    config = annsym.SimulationConfig(mode="sampled", duration=2e-3)
    logged = []
    for amp in (0.05, 0.02):
        result = annsym.simulate(Scenario(robot=PLANAR2, trajectory=Wave(amp)), config, quiet=True, warn=False)
        t, xd = (result.rows[:, result.columns.index(c)] for c in ("t", "xd_1"))
        np.testing.assert_allclose(xd, 1.2 + amp * np.sin(t), rtol=0, atol=1e-12)
        logged.append(xd[-1])
    assert logged[0] != logged[1]
