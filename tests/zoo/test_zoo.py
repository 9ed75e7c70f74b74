"""The quick part of the zoo (issue 18): a few arms through the commands the README prints, with
short runs (tests.zoo.runner.QUICK), as a user types them in a scratch folder: exit status 0 and
no traceback, strict JSON, the C closed loop equal to the Python one, the firmware close to it,
and the derived defaults' tracking figure. ``make zoo`` runs every arm and command."""

from __future__ import annotations

import importlib.util
import json
import math
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

from tests.arms import robot_source
from tests.zoo.runner import (
    C_DOUBLE_REL,
    COMMANDS,
    QEMU_TAU_REL,
    QUICK,
    TRACKING_GOAL_PERCENT,
    Cell,
    run_cell,
)

#: the arms of the quick part and their commands: a built-in planar arm through every command,
#: a URDF arm and a URDF planar arm (task axes) through the Python and C runs
QUICK_CELLS: dict[str, tuple[str, ...]] = {
    "planar2": COMMANDS,
    "ur5": ("verify", "simulate", "simulate-c"),
    "double_pendulum": ("verify", "simulate", "simulate-c"),
}

#: the tools each command needs beyond Python (skipped with the install command without them)
TOOLS: dict[str, tuple[str, ...]] = {
    "simulate-c": ("gcc",),
    "simulate-qemu": ("arm-none-eabi-gcc", "qemu-system-arm"),
    "build-m4": ("arm-none-eabi-gcc",),
    "bench": ("gcc",),
}
#: the commands that write JSON (verify prints a table only)
JSON_COMMANDS = tuple(c for c in COMMANDS if c != "verify")


def _marks(commands: tuple[str, ...]) -> list[pytest.MarkDecorator]:
    """The tools of ``commands`` (skipped with the install command without them)."""
    return [pytest.mark.needs_tool(tool) for c in commands for tool in TOOLS.get(c, ())]


def _cell_cases(kind: str, commands: tuple[str, ...]) -> list:
    """pytest params (arm, command) of the quick cells among ``commands``, key "kind:command"."""
    return [
        pytest.param(arm, c, marks=_marks((c,)), id=f"{arm}-{c}")
        for arm, cells in QUICK_CELLS.items()
        for c in cells
        if c in commands
    ]


def _arm_cases(check: str, needs: tuple[str, ...]) -> list:
    """pytest params (arm) of a check that reads the logs of ``needs``."""
    return [
        pytest.param(arm, marks=_marks(needs), id=arm) for arm, cells in QUICK_CELLS.items() if set(needs) <= set(cells)
    ]


@pytest.fixture(scope="session")
def zoo(tmp_path_factory: pytest.TempPathFactory) -> Callable[[str, str], Cell]:
    """cell(arm, command): the command run once per session in the arm's scratch folder (a
    check's logs are run first: simulate before simulate-c)."""
    root = tmp_path_factory.mktemp("zoo")
    done: dict[tuple[str, str], Cell] = {}

    def cell(arm: str, command: str) -> Cell:
        if robot_source(arm) is None:
            pytest.skip("example-robot-data is not installed (pip install example-robot-data)")
        if command == "mujoco" and importlib.util.find_spec("mujoco") is None:
            pytest.skip("mujoco is not installed (pip install mujoco)")
        if command != "simulate" and command.startswith("simulate"):
            cell(arm, "simulate")
        if (arm, command) not in done:
            done[arm, command] = run_cell(arm, command, root / arm, QUICK)
        return done[arm, command]

    return cell


def _explain(cell: Cell) -> str:
    """What a failing cell's assertion prints: the command and its last stderr line."""
    return f"{' '.join(cell.argv[2:])}\n  -> exit {cell.returncode}: {cell.message}"


@pytest.mark.parametrize(("arm", "command"), _cell_cases("run", COMMANDS))
def test_command_runs(zoo, arm: str, command: str) -> None:
    """The README's command on the arm, from a scratch folder with relative output paths, exits
    with 0 within its time limit and prints no traceback."""
    cell = zoo(arm, command)
    assert cell.ran, _explain(cell)


@pytest.mark.parametrize(("arm", "command"), _cell_cases("json", JSON_COMMANDS))
def test_json_is_strict(zoo, arm: str, command: str) -> None:
    """Every JSON file the command wrote parses with a strict parser (no NaN or Infinity), and it
    wrote at least one."""
    cell = zoo(arm, command)
    assert cell.json_files, f"no JSON written; {_explain(cell)}"
    assert not cell.json_errors, cell.json_errors


@pytest.mark.parametrize("arm", _arm_cases("c≡python", ("simulate", "simulate-c")))
def test_c_equals_python(zoo, arm: str) -> None:
    """The generated C closed loop (double, host) gives the Python sampled loop's τ and e1 on the
    same stamps, ≤ C_DOUBLE_REL relative to each signal's largest magnitude (SPEC §7)."""
    cell = zoo(arm, "simulate-c")
    assert cell.ran, _explain(cell)
    assert cell.figure is not None and cell.figure <= C_DOUBLE_REL, cell.figure


@pytest.mark.parametrize("arm", _arm_cases("qemu≈python", ("simulate", "simulate-qemu")))
def test_firmware_close_to_python(zoo, arm: str) -> None:
    """The Cortex-M4F firmware (float) under QEMU gives the Python run's τ within QEMU_TAU_REL
    relative (float rounding amplified by the loop gain)."""
    cell = zoo(arm, "simulate-qemu")
    assert cell.ran, _explain(cell)
    assert cell.figure is not None and cell.figure <= QEMU_TAU_REL, cell.figure


@pytest.mark.parametrize("arm", _arm_cases("tracking", ("simulate",)))
def test_tracks_to_half_a_percent_of_reach(zoo, arm: str) -> None:
    """With the derived defaults the arm tracks its default trajectory: max ‖e1‖ for t ≥ 2 s is
    at most TRACKING_GOAL_PERCENT of its reach (issue 18's goal)."""
    cell = zoo(arm, "simulate")
    assert cell.ran, _explain(cell)
    assert cell.figure is not None and cell.figure <= TRACKING_GOAL_PERCENT, cell.figure


def test_table_names_every_cell() -> None:
    """The markdown table has a row per arm and a column per command, and says what failed."""
    from tests.zoo.runner import table_markdown

    ok = Cell("planar2", "verify", [], returncode=0, seconds=1.2)
    failed = Cell("planar2", "build-m4", [], returncode=2, seconds=0.4, message="annsym: error: x | y")
    text = table_markdown({"planar2": {"verify": ok, "build-m4": failed}}, ("verify", "build-m4"))
    lines = text.splitlines()
    assert lines[0].startswith("| arm | verify | build-m4 |") and lines[3] == ""
    assert "ok 1 s" in lines[2] and "✗ exit 2 [1]" in lines[2] and lines[4].startswith("[1] `annsym: error: x / y`")


def test_reach_sums_the_chain() -> None:
    """zoo_reach: the two-link planar arm reaches a1 + a2 = 1.8 m; the PUMA's three joints
    a2 + ‖(a3, d3, d4)‖ (the shoulder at the base origin); the SCARA's prismatic travel adds in."""
    from tests.zoo.runner import zoo_reach

    assert zoo_reach("planar2") == pytest.approx(1.8, rel=1e-12)
    assert zoo_reach("puma560") == pytest.approx(0.4318 + float(np.linalg.norm([0.0203, 0.15005, 0.4318])), rel=1e-12)
    assert zoo_reach("puma560_dh") == pytest.approx(zoo_reach("puma560"), rel=1e-12)


def test_strict_json_refuses_what_python_writes(tmp_path: Path) -> None:
    """json.dumps writes Infinity and NaN by default; the zoo's parser refuses both, and
    json_problems names the file."""
    from tests.zoo.runner import json_problems, strict_json

    assert strict_json('{"a": [1, null]}') == {"a": [1, None]}
    for text in (json.dumps({"a": math.inf}), json.dumps([math.nan])):
        with pytest.raises(ValueError, match="not JSON"):
            strict_json(text)
    (tmp_path / "out").mkdir()
    (tmp_path / "out" / "summary.json").write_text(json.dumps({"tau_max": math.inf}))
    files, errors = json_problems(tmp_path, ("out", "missing"))
    assert files == ["out/summary.json"] and errors == ["out/summary.json: not JSON: Infinity"]


def _log(path: Path, t: np.ndarray, e1: np.ndarray, tau: np.ndarray) -> Path:
    """A trajectory.csv with columns t, e1_1, e1_2, tau_1."""
    np.savetxt(path, np.column_stack([t, e1, tau]), delimiter=",", header="t,e1_1,e1_2,tau_1", comments="")
    return path


def test_log_checks(tmp_path: Path) -> None:
    """tracking_percent reads max ‖e1‖ over t ≥ 2 s against the reach; log_deviation compares two
    logs per column relative to the reference's largest magnitude, and refuses other stamps."""
    from tests.zoo.runner import log_deviation, tracking_percent

    t = np.arange(0, 4.001, 0.5)
    e1 = np.zeros((len(t), 2))
    e1[t >= 2, :] = [0.003, 0.004]  # ‖e1‖ = 5 mm from t = 2 s on
    e1[0] = [1.0, 0.0]  # the transient does not count
    tau = np.linspace(1.0, 2.0, len(t))
    ref = _log(tmp_path / "a.csv", t, e1, tau)
    assert tracking_percent(ref, reach=1.0) == pytest.approx(0.5)
    assert math.isnan(tracking_percent(ref, reach=1.0, start=5.0))
    other = _log(tmp_path / "b.csv", t, e1, tau * (1 + 1e-6))
    assert log_deviation(other, ref, ("tau",)) == pytest.approx(1e-6, rel=1e-6)
    assert log_deviation(other, ref, ("e1",)) == 0.0
    assert log_deviation(_log(tmp_path / "c.csv", t + 0.1, e1, tau), ref, ("tau",)) == math.inf
