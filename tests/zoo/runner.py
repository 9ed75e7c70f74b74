"""The zoo: every arm of :data:`tests.arms.ARMS` through every command the README prints.

Each command runs as a user would type it, ``python -m annsym.cli COMMAND ...`` in a scratch
folder of its own arm (relative ``--out``), with a time limit and an address-space limit. A cell
(arm × command) passes when the command exits with 0, prints no ``Traceback``, every JSON file it
wrote parses strictly (no ``Infinity``/``NaN``), and its own check holds:

- ``simulate-c``: the C closed loop (double) equals the Python sampled one, τ and e1 relative to
  each signal's largest magnitude ≤ :data:`C_DOUBLE_REL` (what ``annsym run`` checks);
- ``simulate-qemu``: the Cortex-M4F firmware (float) against the Python run over its stamps,
  τ ≤ :data:`QEMU_TAU_REL` relative (the firmware-against-double bound);
- ``simulate``: the tracking figure, max ‖e1‖ for t ≥ :data:`TRACKING_FROM` s as a percentage
  of the arm's reach (:func:`zoo_reach`), is reported; its goal (:data:`TRACKING_GOAL_PERCENT`)
  is a separate verdict.

``python -m tests.zoo.runner`` (``make zoo``) runs the whole zoo and writes a markdown table;
:mod:`tests.zoo.test_zoo` runs a quick part of it in the test suite.
"""

from __future__ import annotations

import argparse
import itertools
import json
import math
import os
import re
import resource
import signal
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable, Iterable, Sequence
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path

import numpy as np

from tests.arms import ARMS, Arm, robot_source

ROOT = Path(__file__).resolve().parents[2]

#: the commands of a zoo row, in the order they run (simulate first: the C and QEMU runs are
#: compared with its log)
COMMANDS: tuple[str, ...] = (
    "verify",
    "simulate",
    "simulate-c",
    "simulate-qemu",
    "generate",
    "build-m4",
    "bench",
    "study",
    "mujoco",
)
#: C (double) against Python, sampled: τ and e1 relative to their largest magnitude (the bound
#: of ``annsym run``, sim.main_job.C_DOUBLE_REL, and of the test suite, CODEGEN_CLOSED_LOOP_REL)
C_DOUBLE_REL = 1e-9
#: the float firmware under QEMU against the Python run in double: τ relative to max |τ|
#: (tests.tolerances.EMBEDDED_TAU_FLOAT_DOUBLE_REL)
QEMU_TAU_REL = 3e-4
#: two logs' time stamps agree to this [s] (the firmware writes them in float: 1e-3 s steps
#: accumulate to ~1e-8 s)
STAMP_ABS = 1e-6
#: the tracking figure is read over t ≥ TRACKING_FROM [s] of the Python run
TRACKING_FROM = 2.0
#: the goal of issue 18: the derived defaults track to this share of the reach [%]
TRACKING_GOAL_PERCENT = 0.5


@dataclass(frozen=True)
class Settings:
    """How long each command runs and how much it may take."""

    #: simulated time of the Python and C runs [s] (the tracking figure needs > TRACKING_FROM)
    duration: float = 4.0
    #: simulated time under QEMU and with the MuJoCo plant [s]
    qemu_duration: float = 0.25
    mujoco_duration: float = 0.5
    #: study: Monte-Carlo samples and their simulated time [s]
    study_samples: int = 2
    study_duration: float = 1.0
    #: bench: steps per timed run and runs
    bench_steps: int = 200
    bench_runs: int = 1
    #: verify: random samples per check (None: the command's default)
    verify_samples: int | None = None
    #: figures of simulate (the default of the command; the quick part may skip them)
    figures: bool = True
    #: per command: wall-clock limit [s] and address-space limit [MiB]
    timeout_s: float = 1800.0
    memory_mib: int = 8192


#: the quick part of the test suite: short runs, small samples
QUICK = Settings(
    qemu_duration=0.05, mujoco_duration=0.1, study_duration=0.2, verify_samples=50, figures=False, timeout_s=600.0
)


@dataclass
class Cell:
    """The outcome of one command on one arm."""

    arm: str
    command: str
    argv: list[str]
    returncode: int | None = None
    seconds: float = 0.0
    timed_out: bool = False
    traceback: bool = False
    #: the JSON files written, relative to the arm's folder, and the parse errors of any of them
    json_files: list[str] = field(default_factory=list)
    json_errors: list[str] = field(default_factory=list)
    #: what the command's own check measured (see the module docstring) and whether it holds
    figure: float | None = None
    figure_label: str = ""
    check_ok: bool | None = None
    #: the last line of stderr (a failing command's message)
    message: str = ""

    @property
    def ran(self) -> bool:
        """Exited by itself with 0 and printed no traceback."""
        return self.returncode == 0 and not self.timed_out and not self.traceback

    @property
    def ok(self) -> bool:
        """Ran, its JSON is strict and its check (where it has one) holds."""
        return self.ran and not self.json_errors and self.check_ok is not False


# --- the commands ------------------------------------------------------------------------
def scenario_args(arm: Arm, source: str) -> list[str]:
    """The scenario options of ``arm`` (``--robot`` and the chain and task options)."""
    args = ["--robot", source]
    for flag, value in (("--tip", arm.tip), ("--base", arm.base), ("--task-axes", arm.task_axes)):
        if value is not None:
            args += [flag, value]
    return args


def command_args(command: str, settings: Settings) -> list[str]:
    """The arguments of ``command`` after ``annsym``, without the scenario options; every
    output path is relative (the README's ``--out build/your_arm-m4``)."""
    s = settings
    figures = [] if s.figures else ["--no-figures"]
    verify_samples = [] if s.verify_samples is None else ["--samples", str(s.verify_samples)]

    def simulate(duration: float, out: str, *extra: str) -> list[str]:
        return ["simulate", "--mode", "sampled", "--duration", f"{duration:g}", *extra, "--out", out, *figures]

    table: dict[str, list[str]] = {
        "verify": ["verify", *verify_samples],
        "simulate": simulate(s.duration, "sim/python"),
        "simulate-c": simulate(s.duration, "sim/c", "--backend", "c"),
        "simulate-qemu": simulate(s.qemu_duration, "sim/qemu", "--backend", "qemu"),
        "generate": ["generate", "--out", "generated/arm"],
        "build-m4": ["build", "--target", "cortex-m4", "--out", "build/arm-m4"],
        "bench": ["bench", "--steps", str(s.bench_steps), "--runs", str(s.bench_runs), *BENCH_SKIP],
        "study": ["study", "--samples", str(s.study_samples), "--duration", f"{s.study_duration:g}", *STUDY_FAST],
        "mujoco": simulate(s.mujoco_duration, "sim/mujoco", "--plant", "mujoco"),
    }
    return table[command]


#: bench: the slow parts skipped (the embedded rows under QEMU, callgrind), rows kept as JSON
BENCH_SKIP = ("--no-m4", "--no-callgrind", "--json", "bench/bench.json")
#: study: one local worker, no figures (they rerun the worst sample)
STUDY_FAST = ("--workers", "1", "--no-figures", "--out", "study")


#: the folders each command writes into, relative to the arm's folder (its JSON is parsed)
OUTPUTS: dict[str, tuple[str, ...]] = {
    "verify": (),
    "simulate": ("sim/python",),
    "simulate-c": ("sim/c",),
    "simulate-qemu": ("sim/qemu",),
    "generate": ("generated/arm",),
    "build-m4": ("build/arm-m4",),
    "bench": ("bench",),
    "study": ("study",),
    "mujoco": ("sim/mujoco",),
}


def _limits(memory_mib: int) -> Callable[[], None]:
    """A pre-exec hook: the address-space limit (inherited by the compilers and QEMU)."""

    def apply() -> None:
        limit = memory_mib * 1024 * 1024
        resource.setrlimit(resource.RLIMIT_AS, (limit, limit))

    return apply


def run_process(argv: Sequence[str], cwd: Path, settings: Settings) -> tuple[int | None, str, str, bool, float]:
    """(exit status, stdout, stderr, timed out, seconds) of ``argv`` in ``cwd``, with the
    repository on PYTHONPATH, in a session of its own (a time-out ends the whole group)."""
    env = dict(os.environ, PYTHONPATH=str(ROOT), MPLBACKEND="Agg")
    started = time.perf_counter()
    proc = subprocess.Popen(
        list(argv),
        cwd=cwd,
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,
        preexec_fn=_limits(settings.memory_mib),
    )
    try:
        out, err = proc.communicate(timeout=settings.timeout_s)
        timed_out = False
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        out, err = proc.communicate()
        timed_out = True
    return proc.returncode, out, err, timed_out, time.perf_counter() - started


# --- the checks ----------------------------------------------------------------------------
def _refuse_constant(name: str) -> float:
    """parse_constant of a strict parse: NaN, Infinity and -Infinity are not JSON."""
    raise ValueError(f"not JSON: {name}")


def strict_json(text: str) -> object:
    """``text`` parsed as JSON, refusing the constants Python's json writes (NaN, Infinity)."""
    return json.loads(text, parse_constant=_refuse_constant)


def json_problems(folder: Path, outputs: Iterable[str]) -> tuple[list[str], list[str]]:
    """(JSON files, one error line per file that does not parse strictly) under ``outputs``."""
    files, errors = [], []
    for out in outputs:
        for path in sorted((folder / out).rglob("*.json")) if (folder / out).is_dir() else []:
            rel = str(path.relative_to(folder))
            files.append(rel)
            try:
                strict_json(path.read_text())
            except ValueError as exc:
                errors.append(f"{rel}: {exc}")
    return files, errors


def read_log(path: Path) -> tuple[list[str], np.ndarray]:
    """(columns, rows) of a ``trajectory.csv``."""
    with path.open() as f:
        columns = f.readline().strip().split(",")
    rows = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    return columns, rows


def _block(columns: list[str], prefix: str) -> list[int]:
    """Indices of the columns ``prefix_1``, ``prefix_2``, ..."""
    return [k for k, c in enumerate(columns) if c.startswith(prefix + "_") and c[len(prefix) + 1 :].isdigit()]


def log_deviation(log: Path, reference: Path, prefixes: Sequence[str]) -> float:
    """max over ``prefixes`` and their columns of max |log − reference| / max |reference| on the
    stamps both logs hold (the stamps must agree); inf when they do not."""
    cols, rows = read_log(log)
    ref_cols, ref = read_log(reference)
    n = min(len(rows), len(ref))
    if cols != ref_cols or n == 0 or not np.allclose(rows[:n, 0], ref[:n, 0], rtol=0, atol=STAMP_ABS):
        return math.inf
    worst = 0.0
    for prefix in prefixes:
        idx = _block(cols, prefix)
        scale = np.max(np.abs(ref[:n, idx]), axis=0)
        err = np.max(np.abs(rows[:n, idx] - ref[:n, idx]), axis=0)
        worst = max(worst, float(np.max(err / np.maximum(scale, 1e-300))))
    return worst


def tracking_percent(log: Path, reach: float, start: float = TRACKING_FROM) -> float:
    """max ‖e1‖ over t ≥ ``start`` of a run's log, as a percentage of ``reach`` (nan when the
    run is not that long)."""
    cols, rows = read_log(log)
    late = rows[:, 0] >= start - 1e-9
    if not np.any(late):
        return math.nan
    e1 = rows[np.ix_(late, _block(cols, "e1"))]
    return float(100.0 * np.max(np.linalg.norm(e1, axis=1)) / reach)


def zoo_reach(arm: str) -> float:
    """The reach of ``arm`` [m]: the distance from its first moving joint to the next, and so on
    to the tip (each between joint origins at q = 0, all three coordinates, tip offset included),
    plus every prismatic joint's travel.

    Written here until annsym.defaults has a reach of this definition (issue 18)."""
    from annsym.kinematics import link_frames
    from annsym.robots import load_robot
    from annsym.robots.description import RobotDescription

    spec = ARMS[arm]
    robot = load_robot(robot_source(arm), tip=spec.tip, base=spec.base, task_axes=spec.task_axes)
    desc = robot.description
    frames = [ca_frame.full() for ca_frame in _numeric_frames(link_frames, desc)]
    if isinstance(desc, RobotDescription):  # joint i turns about z_{i-1}: at the origin of frame i-1
        origins = [np.zeros(3)] + [T[0:3, 3] for T in frames[: desc.n_actuated - 1]]
        prismatic = [row.prismatic for row in desc.dh[: desc.n_actuated]]
    else:  # joint k's child frame sits at joint k's origin
        moving = [k for k, joint in enumerate(desc.joints) if joint.actuated]
        origins = [frames[k][0:3, 3] for k in moving]
        prismatic = [desc.joints[k].type == "prismatic" for k in moving]
    points = [*origins, frames[-1][0:3, 3]]
    length = sum(float(np.linalg.norm(b - a)) for a, b in itertools.pairwise(points))
    travel = sum(hi - lo for (lo, hi), p in zip(desc.joint_ranges, prismatic, strict=False) if p)
    return length + float(travel)


def _numeric_frames(link_frames: Callable, desc: object) -> list:
    """The link frames of ``desc`` at q = 0 and φ = φ_true, as numbers."""
    import casadi as ca

    q = ca.SX.sym("q", desc.n)  # type: ignore[attr-defined]
    phi = ca.SX.sym("phi", desc.p)  # type: ignore[attr-defined]
    frames = link_frames(desc, q, phi)
    f = ca.Function("frames", [q, phi], frames)
    return list(f(np.zeros(desc.n), np.array(desc.phi_true)))  # type: ignore[attr-defined]


# --- one arm -------------------------------------------------------------------------------
def run_cell(arm: str, command: str, folder: Path, settings: Settings) -> Cell:
    """Run ``command`` on ``arm`` in ``folder`` (its scratch working directory) and check it."""
    source = robot_source(arm)
    if source is None:
        raise FileNotFoundError("example-robot-data is not installed")
    args = command_args(command, settings)
    argv = [sys.executable, "-m", "annsym.cli", args[0], *scenario_args(ARMS[arm], source), *args[1:]]
    cell = Cell(arm, command, argv)
    folder.mkdir(parents=True, exist_ok=True)
    cell.returncode, out, err, cell.timed_out, cell.seconds = run_process(argv, folder, settings)
    cell.traceback = "Traceback" in out or "Traceback" in err
    lines = [line for line in err.strip().splitlines() if line.strip()]
    cell.message = "timed out" if cell.timed_out else (lines[-1] if lines else "")
    cell.json_files, cell.json_errors = json_problems(folder, OUTPUTS[command])
    if cell.ran:
        _check(cell, folder)
    return cell


def _check(cell: Cell, folder: Path) -> None:
    """The command's own check (module docstring), on the logs in ``folder``."""
    python_log = folder / "sim/python/trajectory.csv"
    if cell.command == "simulate-c" and python_log.exists():
        cell.figure = log_deviation(folder / "sim/c/trajectory.csv", python_log, ("tau", "e1"))
        cell.figure_label, cell.check_ok = "C≡Py", cell.figure <= C_DOUBLE_REL
    elif cell.command == "simulate-qemu" and python_log.exists():
        cell.figure = log_deviation(folder / "sim/qemu/trajectory.csv", python_log, ("tau",))
        cell.figure_label, cell.check_ok = "τ≈Py", cell.figure <= QEMU_TAU_REL
    elif cell.command == "simulate":
        cell.figure, cell.figure_label = tracking_percent(python_log, zoo_reach(cell.arm)), "% reach"


def run_arm(
    arm: str,
    folder: Path,
    settings: Settings,
    commands: Sequence[str] = COMMANDS,
    report: Callable[[Cell], None] | None = None,
) -> dict[str, Cell]:
    """Every command of ``commands`` on ``arm``, in ``folder``, in the order of COMMANDS."""
    cells = {}
    for command in (c for c in COMMANDS if c in commands):
        cells[command] = run_cell(arm, command, folder, settings)
        if report is not None:
            report(cells[command])
    return cells


# --- the table -----------------------------------------------------------------------------
def cell_text(cell: Cell | None, notes: list[str] | None = None) -> str:
    """One table cell: ``ok 3 s`` (with the check's figure), or what failed; a failing
    command's message goes into ``notes`` (numbered once each) and the cell names its number."""
    if cell is None:
        return "–"
    shown = cell.figure is not None and cell.command != "simulate"  # its figure has a column
    figure = f" · {_number(cell.figure)}" if shown else ""
    if cell.ok:
        return f"ok {cell.seconds:.0f} s{figure}"
    if cell.timed_out:
        why = "timed out"
    elif not cell.ran:
        why = f"exit {cell.returncode}{' (traceback)' if cell.traceback else ''}" + _note(cell.message, notes)
    elif cell.json_errors:
        # the file's name only: the same defect in every folder is one note
        why = "JSON" + "".join(sorted({_note(Path(e).name, notes) for e in cell.json_errors}))
    else:
        why = cell.figure_label.replace("≡", "≠").replace("≈", "≉")
    return f"✗ {why}, {cell.seconds:.0f} s{figure}"


def _note(message: str, notes: list[str] | None) -> str:
    """`` [k]``, the number of ``message`` in ``notes`` (added if new); "" without notes."""
    if notes is None or not message:
        return ""
    message = _short(message)
    if message not in notes:
        notes.append(message)
    return f" [{notes.index(message) + 1}]"


def _number(value: float) -> str:
    """A figure for the table: 2 significant digits, or 'nan'/'inf'."""
    return f"{value:.2g}" if math.isfinite(value) else str(value)


def _short(message: str, width: int = 160) -> str:
    """``message`` on one line of at most ``width`` characters, safe inside markdown, with
    temporary folders named ``$TMP``."""
    # the same failure in another temporary folder is the same note
    text = re.sub(re.escape(tempfile.gettempdir()) + r"[/\\]" + tempfile.gettempprefix() + r"\w+", "$TMP", message)
    text = text.replace("|", "/").replace("`", "'").strip()
    return text if len(text) <= width else text[: width - 1] + "…"


def table_markdown(results: dict[str, dict[str, Cell]], commands: Sequence[str] = COMMANDS) -> str:
    """The zoo as markdown: one row per arm, one column per command, then the tracking figure
    against its goal; below, the messages of the failing commands, numbered."""
    head = ["arm", *commands, f"max ‖e1‖, t ≥ {TRACKING_FROM:g} s [% of reach]"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    notes: list[str] = []
    for arm, cells in results.items():
        sim = cells.get("simulate")
        tracked = "–"
        if sim is not None and sim.figure is not None:
            tracked = f"{sim.figure:.2f}" + (" ✗" if not sim.figure <= TRACKING_GOAL_PERCENT else "")
        lines.append("| " + " | ".join([arm, *(cell_text(cells.get(c), notes) for c in commands), tracked]) + " |")
    lines += [""] + [f"[{k}] `{note}`  " for k, note in enumerate(notes, 1)]
    return "\n".join(lines).rstrip() + "\n"


def summary_line(cell: Cell) -> str:
    """One progress line per cell."""
    message = "" if cell.ran else f": {_short(cell.message)}"
    return f"{cell.arm:16s} {cell.command:14s} {cell_text(cell)}{message}"


# --- the command ---------------------------------------------------------------------------
def parse_args(argv: Sequence[str] | None) -> argparse.Namespace:
    """The options of ``python -m tests.zoo.runner``."""
    p = argparse.ArgumentParser(prog="python -m tests.zoo.runner", description=__doc__.split("\n\n")[0])
    p.add_argument("--out", type=Path, default=Path("zoo"), help="scratch folder, one subfolder per arm (default zoo/)")
    p.add_argument("--table", type=Path, default=None, help="the markdown table (default OUT/zoo.md)")
    p.add_argument("--arms", default="all", help="comma-separated arms of tests/arms.py (default all)")
    p.add_argument("--commands", default="all", help=f"comma-separated of {', '.join(COMMANDS)} (default all)")
    p.add_argument("--quick", action="store_true", help="the test suite's short runs")
    p.add_argument("--timeout", type=float, default=None, metavar="S", help="per command [s]")
    p.add_argument("--render", type=Path, default=None, metavar="ZOO.json", help="only rewrite the table of a run")
    return p.parse_args(argv)


def save_results(results: dict[str, dict[str, Cell]], path: Path) -> None:
    """Every cell of a run as JSON (what --render reads back); non-finite figures as null."""
    data = {arm: [asdict(c) for c in cells.values()] for arm, cells in results.items()}
    for cells in data.values():
        for c in cells:
            c["figure"] = c["figure"] if c["figure"] is None or math.isfinite(c["figure"]) else None
    path.write_text(json.dumps(data, indent=1, allow_nan=False) + "\n")


def load_results(path: Path) -> dict[str, dict[str, Cell]]:
    """The cells that :func:`save_results` wrote."""
    data = strict_json(path.read_text())
    assert isinstance(data, dict)
    return {arm: {c["command"]: Cell(**c) for c in cells} for arm, cells in data.items()}


def _choose(value: str, known: Sequence[str], what: str) -> list[str]:
    """The comma-separated ``value`` (or ``all``), each checked against ``known``."""
    chosen = list(known) if value == "all" else [v for v in value.split(",") if v]
    unknown = [v for v in chosen if v not in known]
    if unknown:
        raise SystemExit(f"unknown {what}: {', '.join(unknown)} (known: {', '.join(known)})")
    return chosen


def main(argv: Sequence[str] | None = None) -> int:
    """Run the chosen arms and commands, print a line per cell, write the table; exit 1 if a
    cell failed."""
    args = parse_args(argv)
    if args.render is not None:
        results = load_results(args.render)
        ran = [c for c in COMMANDS if any(c in cells for cells in results.values())]
        (args.table or args.render.with_suffix(".md")).write_text(table_markdown(results, ran))
        return 0
    arms = _choose(args.arms, list(ARMS), "arm")
    commands = _choose(args.commands, COMMANDS, "command")
    settings = QUICK if args.quick else Settings()
    if args.timeout is not None:
        settings = replace(settings, timeout_s=args.timeout)
    out = args.out.resolve()
    table = args.table or out / "zoo.md"
    results: dict[str, dict[str, Cell]] = {}
    started = time.perf_counter()
    for arm in arms:
        if robot_source(arm) is None:
            print(f"{arm}: skipped, example-robot-data is not installed", flush=True)
            continue
        results[arm] = run_arm(arm, out / arm, settings, commands, lambda c: print(summary_line(c), flush=True))
        table.parent.mkdir(parents=True, exist_ok=True)
        table.write_text(table_markdown(results, commands))  # after each arm: a partial table survives
        save_results(results, table.with_suffix(".json"))
    failed = sum(not c.ok for cells in results.values() for c in cells.values())
    total = sum(len(cells) for cells in results.values())
    print(f"zoo: {total - failed}/{total} cells ok in {time.perf_counter() - started:.0f} s; table in {table}")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
