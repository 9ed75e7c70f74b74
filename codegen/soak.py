"""``python -m codegen.soak``: hours of closed loop with the generated C, float and double.

One C program (``codegen/soak/soak.c``) runs a scenario (the scenario options ``--robot``,
``--n-hidden``, …; default the paper's) in lockstep at the controller rate (default the
scenario's, 4 kHz for the paper's): A, the double controller (``speed_double`` of the
scenario's tree, :func:`codegen.host.scenario_tree`; ``generated_c/`` for the paper's) in
closed loop with its own double plant (the tree's ``host/``: RK4 of eq. 4, the scenario's
friction and disturbance), from the scenario's q(0); B, the float controller
(``speed_float``) in closed loop with its own plant; C, a float controller fed A's
measurements (a shadow whose torque is never applied). Every sample every controller's
state is checked with ``annsym_check_state`` (φ̂ in its box (28), both traces within (29)).

The desired trajectory is the scenario's, made periodic (:func:`soak_trajectory`): a line
is driven back and forth (:class:`annsym.trajectory.BackAndForthLine`, the paper's line for
the paper's scenario), a circle is periodic as it is. It is exported by CasADi code
generation into the build folder at build time, with the sizes and q(0) in
``soak_config.h``: the C evaluates the same expressions as the Python.

Both builds export the same ``annsym_*`` names; the float build's objects get theirs
renamed (``objcopy --redefine-syms``) so the two link into one program, each behind a
precision-neutral face (``codegen/soak/soak_controller.c``, compiled once per build).

Why both B and C: B answers "does the float controller track as well as the double one
over an hour" (e1 and τ of two closed loops), C isolates the controller's own rounding
(same inputs, so τ_C − τ_A and φ̂_C − φ̂_A are float rounding accumulated in the adaptive
state, with no plant feedback to damp or amplify it).

    python -m codegen.soak --minutes 60        # the issue's hour: 14.4 M samples x 3
    python -m codegen.soak --seconds 20 --report-period 5
    python -m codegen.soak --robot planar2 --n-hidden 12 --seconds 20 --report-period 5
"""

from __future__ import annotations

import argparse
import hashlib
import json
import math
import os
import shutil
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

import casadi as ca
import numpy as np

from annsym.cli import UserError, add_scenario_arguments, scenario_from_args
from annsym.scenario import Scenario
from annsym.trajectory import BackAndForthLine, Circle, Line, Trajectory
from codegen.compile import OPT_FLAGS, STRICT_FLAGS, compiler
from codegen.generator import DEFAULT_OUT
from codegen.host import plant_substeps, scenario_tree

ROOT = Path(__file__).resolve().parents[1]
SOAK_SRC = Path(__file__).resolve().parent / "soak"
DEFAULT_WORKDIR = ROOT / "build" / "soak"
#: the controller builds run side by side (the unrolled ones, as on the robot)
DOUBLE_BUILD, FLOAT_BUILD = "speed_double", "speed_float"
#: period of the back-and-forth line [s]: 10 s out along the scenario's line (the paper's
#: for the paper's scenario), 10 s back
TRAJECTORY_PERIOD = 20.0
#: CasADi options of the trajectory code (int indices as the generated tree; static helpers)
TRAJECTORY_OPTIONS: dict[str, object] = {
    "casadi_int": "int",
    "casadi_real": "double",
    "static_aux": True,
    "with_header": True,
    "with_export": False,
    "verbose": False,
    "prefix": "soak_",
}
#: CSV columns of the soak program, in order
COLUMNS = (
    "period",
    "t_end",
    "e1_A_max",
    "e1_B_max",
    "tau_A_max",
    "tau_B_max",
    "de1_AB_max",
    "dtau_AB_max",
    "dtau_AC_max",
    "dphi_AC_end",
    "trace_W_ratio_max",
    "trace_V_ratio_max",
    "phi_margin_min",
    "errors",
    "warnings",
    "check_failures",
    "wall_s",
)


class SoakBuildError(RuntimeError):
    """A compiler, objcopy or nm call failed; the message holds the command and output."""


def _run(cmd: Sequence[str]) -> str:
    proc = subprocess.run(list(cmd), capture_output=True, text=True, check=False)
    if proc.returncode != 0:
        raise SoakBuildError(f"{' '.join(cmd)}\n{proc.stdout}{proc.stderr}")
    return proc.stdout


def _digest(paths: Sequence[Path], extra: Sequence[str]) -> str:
    h = hashlib.sha256()
    for item in extra:
        h.update(item.encode() + b"\0")
    for path in paths:
        h.update(path.name.encode() + b"\0" + path.read_bytes() + b"\0")
    return h.hexdigest()[:16]


def _compile(source: Path, includes: Sequence[Path], flags: Sequence[str], out_dir: Path) -> Path:
    headers = sorted(p for d in includes for p in Path(d).glob("*.h"))
    obj = out_dir / f"{source.stem}-{_digest([source, *headers], [compiler(), *flags])}.o"
    if not obj.is_file():
        out_dir.mkdir(parents=True, exist_ok=True)
        tmp = obj.with_name(f"{obj.name}.tmp{os.getpid()}")
        _run([compiler(), *flags, *(f"-I{d}" for d in includes), "-c", str(source), "-o", str(tmp)])
        tmp.replace(obj)
    return obj


def soak_trajectory(trajectory: Trajectory, period: float = TRAJECTORY_PERIOD) -> Trajectory:
    """The periodic trajectory the soak drives: a :class:`Line` back and forth with ``period``
    [s] (:class:`BackAndForthLine`), a :class:`Circle` or a back-and-forth line as it is."""
    if isinstance(trajectory, BackAndForthLine | Circle):
        return trajectory
    if isinstance(trajectory, Line):
        return BackAndForthLine(trajectory.start, trajectory.velocity, period)
    raise ValueError(f"the soak needs a periodic trajectory; cannot make {trajectory!r} one")


def trajectory_period(trajectory: Trajectory) -> float:
    """The period [s] of a trajectory of :func:`soak_trajectory`."""
    return float(trajectory.period)  # type: ignore[union-attr]


def trajectory_function(trajectory: Trajectory | None = None, period: float = TRAJECTORY_PERIOD) -> ca.Function:
    """``soak_trajectory(t) -> xd, xd_dot, xd_ddot``: the expressions of
    :func:`soak_trajectory` of ``trajectory`` (None: the paper's scenario's line) under the C
    name of the soak."""
    traj = trajectory if trajectory is not None else Scenario().trajectory
    f = soak_trajectory(traj, period).function()  # type: ignore[arg-type]
    ins = f.sx_in()
    return ca.Function("soak_trajectory", ins, f.call(ins), f.name_in(), f.name_out())


def write_trajectory(directory: Path, scenario: Scenario | None = None, period: float = TRAJECTORY_PERIOD) -> Path:
    """``soak_trajectory.c`` / ``.h`` generated by CasADi and ``soak_config.h`` (the robot's
    sizes, q(0), the trajectory's work size) of ``scenario`` (None: the paper's) into
    ``directory``; returns the .c."""
    scenario = scenario if scenario is not None else Scenario()
    directory.mkdir(parents=True, exist_ok=True)
    f = trajectory_function(scenario.trajectory, period)  # type: ignore[arg-type]
    cg = ca.CodeGenerator("soak_trajectory", TRAJECTORY_OPTIONS)
    cg.add(f)
    cg.generate(str(directory) + "/")
    robot = scenario.robot
    config = [
        "/* Generated by codegen/soak.py -- do not edit. */",
        f"/* {scenario.description} */",
        "#ifndef SOAK_CONFIG_H",
        "#define SOAK_CONFIG_H",
        f"#define SOAK_N {robot.n}",
        f"#define SOAK_M {robot.m}",
        f"#define SOAK_P {robot.p}",
        "#define SOAK_Q0 {" + ", ".join(repr(float(v)) for v in scenario.q0) + "}",
        f"#define SOAK_TRAJ_SZ_W {max(1, f.sz_w())}",
        "#endif",
        "",
    ]
    (directory / "soak_config.h").write_text("\n".join(config))
    return directory / "soak_trajectory.c"


def resolve_tree(tree: Path | None, scenario: Scenario) -> Path:
    """``tree`` (checked: generated for the scenario's sizes) or the scenario's tree."""
    if tree is None:
        return scenario_tree(scenario)
    manifest = Path(tree) / "manifest.json"
    if not manifest.is_file():
        raise FileNotFoundError(f"{tree} holds no generated tree (manifest.json missing)")
    sizes = json.loads(manifest.read_text())["sizes"]
    if sizes != {k: scenario.sizes[k] for k in sizes}:
        raise ValueError(f"{tree} is generated for sizes {sizes}, not those of {scenario.robot.name}")
    return Path(tree)


def _defined_annsym_symbols(objects: Sequence[Path]) -> list[str]:
    names = set()
    for obj in objects:
        for line in _run(["nm", "--defined-only", "--extern-only", str(obj)]).splitlines():
            parts = line.split()
            if len(parts) == 3 and parts[2].startswith("annsym_"):
                names.add(parts[2])
    return sorted(names)


def _renamed(objects: Sequence[Path], mapping: Path, out_dir: Path) -> list[Path]:
    out = []
    for obj in objects:
        target = out_dir / f"{obj.stem}-f.o"
        _run(["objcopy", f"--redefine-syms={mapping}", str(obj), str(target)])
        out.append(target)
    return out


def build_soak(
    workdir: Path = DEFAULT_WORKDIR,
    tree: Path | None = None,
    period: float = TRAJECTORY_PERIOD,
    *,
    scenario: Scenario | None = None,
) -> Path:
    """The soak executable of ``scenario`` (None: the paper's), built in ``workdir`` from the
    generated ``tree`` (None: the scenario's; cached); ``period`` [s] of a line driven back
    and forth."""
    scenario = scenario if scenario is not None else Scenario()
    workdir, tree = Path(workdir), resolve_tree(tree, scenario)
    for tool in ("nm", "objcopy"):
        if shutil.which(tool) is None:
            raise SoakBuildError(f"{tool} not found; install with: apt-get install -y binutils")
    host = tree / "host"
    staging = workdir / "gen" / f".tmp{os.getpid()}"
    shutil.rmtree(staging, ignore_errors=True)
    write_trajectory(staging, scenario, period)
    gen = staging.parent / _digest(sorted(staging.iterdir()), [])  # one folder per content
    try:
        os.replace(staging, gen)
    except OSError:  # there already (a concurrent or an earlier build)
        shutil.rmtree(staging, ignore_errors=True)
    traj_c = gen / "soak_trajectory.c"
    obj = workdir / "obj"
    strict = (*STRICT_FLAGS, *OPT_FLAGS)
    loose = ("-std=c99", *OPT_FLAGS)  # CasADi output (unused-parameter warnings)
    objects = [
        _compile(SOAK_SRC / "soak.c", [SOAK_SRC, host, gen], strict, obj),
        _compile(traj_c, [gen], loose, obj / "gen"),
        _compile(host / "annsym_plant.c", [host], strict, obj / "host"),
        _compile(host / "annsym_plant_casadi.c", [host], strict, obj / "host"),
    ]
    per_build = {}
    for build, prefix in ((DOUBLE_BUILD, "soak_double_"), (FLOAT_BUILD, "soak_float_")):
        ctl = tree / build
        if not (ctl / "annsym.h").is_file():
            raise FileNotFoundError(f"{ctl} holds no generated build (annsym.h missing)")
        flags = (*strict, f"-DSOAK_PREFIX={prefix}")
        per_build[build] = [
            _compile(SOAK_SRC / "soak_controller.c", [ctl, SOAK_SRC, gen], flags, obj / build),
            _compile(ctl / "annsym.c", [ctl], strict, obj / build),
            _compile(ctl / "annsym_controller_casadi.c", [ctl], strict, obj / build),
        ]
    objects += per_build[DOUBLE_BUILD]
    float_objects = per_build[FLOAT_BUILD]
    symbols = _defined_annsym_symbols(float_objects)
    mapping = obj / FLOAT_BUILD / "rename.txt"
    mapping.write_text("".join(f"{s} annsymf{s[len('annsym') :]}\n" for s in symbols))
    objects += _renamed(float_objects, mapping, obj / FLOAT_BUILD)
    exe = workdir / f"soak-{_digest(objects, [compiler()])}"
    if not exe.is_file():
        tmp = exe.with_name(f"{exe.name}.tmp{os.getpid()}")
        _run([compiler(), *OPT_FLAGS, "-o", str(tmp), *map(str, objects), "-lm"])
        tmp.replace(exe)
    return exe


@dataclass(frozen=True)
class SoakResult:
    """Rows of the soak (one per report period, :data:`COLUMNS`), and the run's figures."""

    rows: np.ndarray
    steps: int
    rate: float
    wall_seconds: float
    returncode: int
    stderr: str

    def column(self, name: str) -> np.ndarray:
        return self.rows[:, COLUMNS.index(name)] if len(self.rows) else np.zeros(0)

    @property
    def simulated_hours(self) -> float:
        return self.steps / self.rate / 3600.0


def run_soak(
    seconds: float,
    rate: float | None = None,
    report_period: float = 60.0,
    workdir: Path = DEFAULT_WORKDIR,
    tree: Path | None = None,
    disturbance_gain: float | None = None,
    on_line: Callable[[str], None] | None = None,
    *,
    scenario: Scenario | None = None,
) -> SoakResult:
    """Build and run the soak of ``scenario`` (None: the paper's) for ``seconds`` of simulated
    time at ``rate`` [Hz] (None: the scenario's sample rate), plant RK4 steps of at most
    1e-4 s or the friction's stiffness bound (:func:`codegen.host.plant_substeps`, as the
    Python simulation), one row per
    ``report_period`` [s], τ_ed times ``disturbance_gain`` (None: the scenario's); ``tree``:
    a generated tree of the scenario (None: :func:`codegen.host.scenario_tree`); ``on_line``
    gets every CSV line as it is printed."""
    scenario = scenario if scenario is not None else Scenario()
    rate = scenario.sample_rate if rate is None else rate
    gain = scenario.disturbance_gain if disturbance_gain is None else disturbance_gain
    for name, v in (("seconds", seconds), ("rate", rate), ("report_period", report_period), ("gain", gain)):
        if not (np.isfinite(v) and (v > 0 or (name == "gain" and v == 0))):
            raise ValueError(f"{name} must be a finite number > 0, got {v}")
    exe = build_soak(workdir, tree, scenario=scenario)
    cmd = [
        str(exe),
        "--seconds",
        repr(float(seconds)),
        "--rate",
        repr(float(rate)),
        "--report-period",
        repr(float(report_period)),
        "--substeps",
        str(plant_substeps(rate, scenario)),
        "--disturbance",
        repr(float(gain)),
    ]
    started = time.monotonic()
    with tempfile.TemporaryFile(mode="w+") as err:
        proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=err, text=True)
        assert proc.stdout is not None
        lines = []
        for line in proc.stdout:
            if line.strip():
                lines.append(line.strip())
                if on_line is not None:
                    on_line(line.strip())
        returncode = proc.wait()
        err.seek(0)
        stderr = err.read()
    wall = time.monotonic() - started
    if not lines or lines[0].split(",") != list(COLUMNS):
        raise SoakBuildError(f"soak printed no table (exit {returncode}): {stderr.strip()}")
    rows = np.array([[float(x) for x in ln.split(",")] for ln in lines[1:]], dtype=float).reshape(-1, len(COLUMNS))
    return SoakResult(rows, round(seconds * rate), rate, wall, returncode, stderr)


#: header cells of :func:`format_table` (``|`` inside a cell is escaped by :func:`md_row`)
TABLE_HEADER = (
    "max ‖e1‖ A double [mm]",
    "max ‖e1‖ B float [mm]",
    "max ‖τ‖ A [N m]",
    "max ‖e1_B − e1_A‖ [m]",
    "max ‖τ_B − τ_A‖ [N m]",
    "max ‖τ_C − τ_A‖ [N m]",
    "max |φ̂_C − φ̂_A| [m]",
    "max Tr W / W_m",
    "max Tr V / V_m",
    "min φ̂ margin [m]",
    "errors",
    "warnings",
    "check fails",
)


def md_row(cells: Sequence[str]) -> str:
    """One Markdown table row; a ``|`` inside a cell is escaped so it does not split the cell."""
    return "| " + " | ".join(str(c).replace("|", "\\|") for c in cells) + " |"


def format_table(result: SoakResult, period_label: str = "min") -> str:
    """The per-period table (Markdown: as many cells in every row as in the header) and a
    summary line."""
    header = (period_label, *TABLE_HEADER)
    lines = [md_row(header), "|" + "---|" * len(header)]
    for r in result.rows:
        c = dict(zip(COLUMNS, r, strict=True))
        cells = (
            f"{int(c['period'])}",
            f"{1e3 * c['e1_A_max']:.3f}",
            f"{1e3 * c['e1_B_max']:.3f}",
            f"{c['tau_A_max']:.1f}",
            f"{c['de1_AB_max']:.2e}",
            f"{c['dtau_AB_max']:.2e}",
            f"{c['dtau_AC_max']:.2e}",
            f"{c['dphi_AC_end']:.2e}",
            f"{c['trace_W_ratio_max']:.6f}",
            f"{c['trace_V_ratio_max']:.6f}",
            f"{c['phi_margin_min']:.4f}",
            f"{int(c['errors'])}",
            f"{int(c['warnings'])}",
            f"{int(c['check_failures'])}",
        )
        assert len(cells) == len(header)
        lines.append(md_row(cells))
    col = result.column
    lines.append("")
    lines.append(
        f"{result.steps} samples x 3 controllers ({result.simulated_hours:.4f} h simulated at {result.rate:g} Hz) "
        f"in {result.wall_seconds:.0f} s wall; max ‖e1‖ {1e3 * col('e1_A_max').max():.3f} mm (double), "
        f"{1e3 * col('e1_B_max').max():.3f} mm (float); errors {int(col('errors').sum())}, "
        f"warnings {int(col('warnings').sum())}, check_state failures {int(col('check_failures').sum())}; "
        f"exit status {result.returncode}"
    )
    return "\n".join(lines)


def _progress(line: str) -> None:
    if not line.startswith("period"):
        c = dict(zip(COLUMNS, line.split(","), strict=False))
        print(
            f"  period {c['period']}: t = {float(c['t_end']):.0f} s, max ‖e1‖ {1e3 * float(c['e1_A_max']):.3f} mm "
            f"(double) {1e3 * float(c['e1_B_max']):.3f} mm (float), wall {float(c['wall_s']):.0f} s",
            file=sys.stderr,
            flush=True,
        )


def main(argv: Sequence[str] | None = None) -> int:
    from codegen.progress import enabled as progress_enabled

    parser = argparse.ArgumentParser(
        prog="python -m codegen.soak", description=__doc__.splitlines()[0].split(": ", 1)[-1]
    )
    length = parser.add_mutually_exclusive_group()
    length.add_argument("--minutes", type=float, help="simulated time [min] (default 60)")
    length.add_argument("--seconds", type=float, help="simulated time [s]")
    parser.add_argument(
        "--rate", type=float, default=None, help="controller rate [Hz] (default: the scenario's, 4000 for the paper's)"
    )
    parser.add_argument("--report-period", type=float, default=60.0, help="seconds per table row (default 60)")
    parser.add_argument(
        "--tree",
        type=Path,
        default=None,
        help=f"generated tree (default: the scenario's; {DEFAULT_OUT.name}/ for the paper's)",
    )
    parser.add_argument("--workdir", type=Path, default=DEFAULT_WORKDIR, help="build folder (default build/soak)")
    parser.add_argument(
        "--quiet", action="store_true", help="no progress lines on stderr (none either when stderr is not a terminal)"
    )
    add_scenario_arguments(parser, params=False)
    args = parser.parse_args(argv)
    for option, value in (
        ("--minutes", args.minutes),
        ("--seconds", args.seconds),
        ("--rate", args.rate),
        ("--report-period", args.report_period),
    ):
        if value is not None and not (math.isfinite(value) and value > 0):
            print(f"codegen.soak: error: {option}: must be a finite number > 0, got {value:g}", file=sys.stderr)
            return 2
    seconds = args.seconds if args.seconds is not None else 60.0 * (args.minutes if args.minutes is not None else 60)
    try:
        scenario: Scenario = scenario_from_args(args)  # type: ignore[assignment]
        result = run_soak(
            seconds,
            args.rate,
            args.report_period,
            args.workdir,
            args.tree,
            on_line=_progress if progress_enabled(args.quiet) else None,  # a terminal only
            scenario=scenario,
        )
    except (UserError, SoakBuildError, FileNotFoundError, ValueError) as exc:
        print(f"codegen.soak: error: {exc}", file=sys.stderr)
        return 2
    label = "min" if args.report_period == 60.0 else f"{args.report_period:g} s"
    print(format_table(result, label))
    if result.stderr.strip():
        print(result.stderr.strip(), file=sys.stderr)
    return result.returncode


if __name__ == "__main__":
    sys.exit(main())
