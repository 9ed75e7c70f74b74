"""``annsym verify``: the command, its table, its exit status and its tolerances."""

from __future__ import annotations

import dataclasses
import re
from pathlib import Path

import numpy as np
import pytest

from annsym import cli, verify
from annsym.robot import Planar2Link, RobotModel
from annsym.robots import PLANAR2
from tests import tolerances as tol

#: tolerances that annsym.verify and tests/tolerances.py must both define, with equal values
SHARED_TOLERANCES = [
    "FK_ZERO_ABS",
    "FK_DH_ABS",
    "JACOBIAN_FD_REL",
    "REGRESSOR_ABS",
    "MASS_SYMMETRY_REL",
    "MOTOR_INERTIA_ABS",
    "MDOT_FD_REL",
    "SKEW_ABS",
    "CORIOLIS_REL",
    "GRAVITY_FD_REL",
    "CLOSED_FORM_REL",
    "LITERATURE_ABS",
    "ENERGY_REL",
    "ENERGY_MONOTONE_REL",
]

#: the beginnings of the rows that the issue asks for
ISSUE_CHECKS = [
    "x(0) = reference",
    "J vs FD of h",
    "J v − Y_J φ",
    "Y_J depends on φ",
    "nnz ∂²h/∂φ²",
    "M − Mᵀ",
    "−λ_min(M) < 0",
    "M − M(Jm=0) − diag(Jm G²)",
    "Ṁ − 2V skew",
    "energy drift, no friction",
    "energy rise per step, friction",
    "G vs FD of P",
    "M vs closed form",
    "G vs closed form",
    "G(0) vs literature",
]

DATA = Path(__file__).resolve().parents[1] / "data" / "robots"

HEADER = re.compile(r"^check\s+equation\s+max error\s+tolerance\s+result$", re.MULTILINE)
BOUNDS = re.compile(r"m1 = min λ_min\(M\) = (\S+) kg m², m2 = max λ_max\(M\) = (\S+) kg m²")


def rows(output: str) -> list[str]:
    """The table rows (between the dashed rule and the Property 2 line)."""
    lines = output.splitlines()
    start = next(i for i, line in enumerate(lines) if line.startswith("-----")) + 1
    end = next(i for i, line in enumerate(lines) if line.startswith("Property 2"))
    return lines[start:end]


def test_tolerances_match_the_test_suite() -> None:
    """The tolerances printed by ``annsym verify`` are the test suite's (one value each)."""
    for name in SHARED_TOLERANCES:
        assert getattr(verify, name) == getattr(tol, name), name


@pytest.mark.parametrize("robot", ["puma560", "planar2"])
def test_verify_command_passes_and_prints_the_table(robot: str, capsys: pytest.CaptureFixture[str]) -> None:
    """``annsym verify --robot R`` exits 0; every row (Properties 1–3, eqs. 1–5) passes.

    The table has the columns check, equation, max error, tolerance, result, and the
    Property 2 line reports 0 < m1 ≤ m2.
    """
    assert cli.main(["verify", "--robot", robot]) == 0
    out = capsys.readouterr().out
    assert HEADER.search(out)
    table = rows(out)
    for name in ISSUE_CHECKS:
        assert sum(line.startswith(name) for line in table) == 1, name
    assert all(re.search(r"\s(pass|skip)(\s|$)", line) for line in table), out
    assert "FAIL" not in out
    m1, m2 = (float(x) for x in BOUNDS.search(out).groups())
    assert 0 < m1 <= m2
    assert "all checks passed" in out


def test_verify_exits_nonzero_when_a_check_fails(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    """A failing row (here: x(0) held to an impossible tolerance) makes the exit status 1."""
    monkeypatch.setattr(verify, "FK_ZERO_ABS", -1.0)
    assert cli.main(["verify", "--robot", "planar2", "--samples", "20"]) == 1
    out = capsys.readouterr().out
    failing = [line for line in rows(out) if "FAIL" in line]
    assert len(failing) == 1 and failing[0].startswith("x(0)")
    assert "1 check(s) FAILED" in out


def test_verify_rejects_a_bad_sample_count(capsys: pytest.CaptureFixture[str]) -> None:
    """``--samples 0`` is a user error: one line on stderr, exit status 2."""
    assert cli.main(["verify", "--robot", "planar2", "--samples", "0"]) == 2
    assert "--samples must be >= 1" in capsys.readouterr().err


def test_checks_are_reproducible_from_the_seed() -> None:
    """Seeded samples: the same seed gives the same errors, another seed other samples."""
    robot = Planar2Link()
    first = verify.run_checks(robot, samples=50, seed=7)
    again = verify.run_checks(robot, samples=50, seed=7)
    other = verify.run_checks(robot, samples=50, seed=8)
    assert [r.max_error for r in first] == [r.max_error for r in again]
    assert [r.max_error for r in first] != [r.max_error for r in other]


def test_a_new_robot_runs_every_generic_check_unchanged() -> None:
    """A robot unknown to verify (no closed form, no reference) still runs all generic checks
    (eqs. 1–5, Properties 1–3); only the per-robot hand checks are skipped."""
    renamed = RobotModel(dataclasses.replace(PLANAR2, name="planar2-copy"))
    results = verify.run_checks(renamed, samples=50, seed=1)
    skipped = {r.check for r in results if r.skipped}
    assert skipped == {
        "x(0) = reference [m]",
        "M vs closed form (rel.)",
        "G vs closed form (rel.)",
        "G(0) vs literature [N m]",
    }
    assert all(r.passed for r in results if not r.skipped)


@pytest.mark.parametrize(
    ("args", "product"),
    [
        (["--robot", str(DATA / "scara.urdf"), "--tip", "tool0"], "h vs numpy chain product"),
        (["--robot", str(DATA / "scara.urdf"), "--tip", "tool0", "--uncertain", "elbow.origin.x,wrist.origin.y"], None),
        (["--robot", str(DATA / "scara_dh.toml")], "h vs numpy DH product"),
    ],
)
def test_verify_runs_on_urdf_and_data_files(
    args: list[str], product: str | None, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    """``annsym verify --robot FILE [--tip LINK] [--uncertain ...]``: every generic row
    (eqs. 1–5, Properties 1–3) passes for a URDF chain and a DH data file; the per-robot
    hand rows are skipped; the joints and uncertain parameters are listed. (Free swings
    cut short for time: ENERGY_MAX_INSTRUCTIONS = 1e7.)"""
    monkeypatch.setattr(verify, "ENERGY_MAX_INSTRUCTIONS", 1e7)
    assert cli.main(["verify", *args, "--samples", "50"]) == 0
    out = capsys.readouterr().out
    assert "all checks passed" in out and "FAIL" not in out
    assert "joints: shoulder, elbow, quill, wrist" in out
    if product:
        assert any(line.startswith(product) and " pass" in line for line in rows(out))
    else:
        assert "uncertain φ_J: elbow.origin.x, wrist.origin.y" in out
    assert sum(" skip" in line for line in rows(out)) == 4


def test_verify_of_the_puma_data_file_runs_the_puma_hand_checks(
    capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    """The PUMA as a data file is the PUMA: its closed forms and literature values apply
    (nothing skipped; free swings cut short for time)."""
    monkeypatch.setattr(verify, "ENERGY_MAX_INSTRUCTIONS", 1e7)
    assert cli.main(["verify", "--robot", str(DATA / "puma560.toml"), "--samples", "20"]) == 0
    out = capsys.readouterr().out
    assert "skip" not in out and "all checks passed" in out


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--robot", "puma999"], "neither a built-in robot"),
        (["--robot", str(DATA / "scara.urdf")], "choose the tip link (tip=, --tip)"),
        (["--robot", str(DATA / "scara.urdf"), "--tip", "tool0", "--uncertain", "x.origin.y"], "is not on the chain"),
        (["--robot", "puma560", "--tip", "link3"], "a built-in robot takes no tip"),
    ],
)
def test_verify_robot_errors_are_one_line(args: list[str], message: str, capsys: pytest.CaptureFixture[str]) -> None:
    """A robot that cannot be loaded is a user error: one line on stderr, exit status 2."""
    assert cli.main(["verify", *args, "--samples", "5"]) == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1


def test_evaluate_returns_one_matrix_per_point() -> None:
    """``evaluate`` maps a Function over N points: N×rows×cols, in the order of the points."""
    robot = Planar2Link()
    q = np.array([[0.1, 0.2], [0.3, -0.4], [1.0, 2.0]])
    (M,) = verify.evaluate(robot.mass_matrix, q)
    assert M.shape == (3, 2, 2)
    for k in range(3):
        np.testing.assert_array_equal(M[k], np.array(robot.mass_matrix(q[k])))


@pytest.mark.parametrize(("robot", "n_hidden"), [("puma560", 60), ("planar3", 5)])
def test_verify_checks_the_exported_step_for_n_hidden(
    robot: str, n_hidden: int, capsys: pytest.CaptureFixture[str]
) -> None:
    """``annsym verify --n-hidden N`` adds a row: the staged controller_step (what the C runs)
    equals its one-graph form (SPEC §7) for that N_h, here also for a redundant arm."""
    assert cli.main(["verify", "--robot", robot, "--n-hidden", str(n_hidden), "--samples", "20"]) == 0
    out = capsys.readouterr().out
    line = next(line for line in rows(out) if line.startswith("staged step vs one graph"))
    assert f"N_h = {n_hidden}" in line and line.rstrip().endswith("pass")
    assert cli.main(["verify", "--robot", robot, "--n-hidden", "0"]) == 2
