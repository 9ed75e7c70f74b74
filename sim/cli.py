"""``annsym simulate``: the closed loop of a scenario (the paper's Section 5 by default), with the
Python, C or QEMU backend."""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

import numpy as np

from annsym.cli import (
    UserError,
    add_force_argument,
    add_scenario_arguments,
    limits_from_args,
    scenario_from_args,
    staged_dir,
)
from annsym.scenario import Scenario
from codegen.embedded.targets import DEFAULT_TARGET
from codegen.embedded.targets import TARGETS as EMBEDDED_TARGETS
from codegen.outdir import out_path
from sim.outputs import summary, tracking_line, write_csv, write_summary
from sim.simulate import (
    SimulationConfig,
    SimulationDivergedError,
    SimulationError,
    SimulationResult,
    check_log_size,
    check_work,
    scenario_warnings,
    simulate,
)


def _preset_trajectories() -> str:
    """'robot: name, name, ...' for every robot with a preset (annsym.robots.presets)."""
    from annsym.robots.presets import PRESETS

    return "; ".join(f"{robot}: {', '.join(name for name, _ in p.trajectories)}" for robot, p in PRESETS.items())


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--mode",
        choices=("continuous", "sampled"),
        default="continuous",
        help="the paper's continuous laws, or the sampled controller of the C code",
    )
    p.add_argument(
        "--rate",
        type=float,
        default=None,
        metavar="HZ",
        help="controller rate in sampled mode (default: the parameters' sample_rate, 4000 Hz for the paper)",
    )
    p.add_argument("--duration", type=float, default=10.0, metavar="S", help="simulated time [s] (default 10)")
    add_scenario_arguments(p)
    p.add_argument(
        "--trajectory",
        default=None,
        metavar="NAME|FILE.csv",
        help=f"one of the robot's trajectories ({_preset_trajectories()}; derived robots: "
        "circle, line; default: the robot's first) or a CSV file with columns t,xd_1..xd_m "
        "[,xd_dot_1..m[,xd_ddot_1..m]]",
    )
    p.add_argument("--no-disturbance", action="store_true", help="switch the paper's tau_ed off")
    p.add_argument("--no-friction", action="store_true", help="plant without friction")
    p.add_argument(
        "--backend",
        choices=("python", "c", "qemu"),
        default="python",
        help="python: compiled CasADi Functions; c: the generated C on the host; qemu: the firmware of --target "
        "under QEMU",
    )
    p.add_argument(
        "--plant",
        choices=("symbolic", "mujoco"),
        default="symbolic",
        help="symbolic: our model of eq. (4); mujoco: a MuJoCo model of the same robot (--mode sampled, "
        "--backend python)",
    )
    p.add_argument(
        "--precision",
        choices=("double", "float"),
        default=None,
        help="precision of the C controller: --backend c (default double) or qemu (default float; double on the "
        "cortex-m7 only)",
    )
    p.add_argument(
        "--target",
        choices=tuple(EMBEDDED_TARGETS),
        default=None,
        help="--backend qemu: the emulated microcontroller (default cortex-m4: a Cortex-M4F; cortex-m7 with a "
        "double-precision FPU; riscv32: rv32imafc)",
    )
    p.add_argument(
        "--out",
        type=out_path,
        default=Path("out/simulate"),
        metavar="DIR",
        help="output folder: trajectory.csv, summary.json, figures (default out/simulate); a new or empty folder, "
        "or one of an earlier simulate, whose files this run replaces (no other file is touched)",
    )
    add_force_argument(p)
    add_sensing_arguments(p)
    p.add_argument("--no-figures", action="store_true", help="skip the PNG figures")
    p.add_argument("--quiet", action="store_true", help="no progress or messages")


def add_sensing_arguments(p: argparse.ArgumentParser) -> None:
    """The simulated sensors (annsym.sensing; sampled mode, python and c backends), over the
    [sensing] table of --config."""
    g = p.add_argument_group("sensing (--mode sampled; each option over --sensing and the [sensing] table of --config)")
    g.add_argument("--sensing", choices=("none", "realistic"), default=None, help="preset (default: none, ideal)")
    g.add_argument(
        "--encoder-counts",
        default=None,
        metavar="N[,N...]|off",
        help="encoder counts per revolution (per metre for a prismatic joint), one or one per joint",
    )
    g.add_argument("--encoder-rounding", choices=("floor", "nearest"), default=None, help="encoder reading (floor)")
    g.add_argument(
        "--velocity-cutoff",
        default=None,
        metavar="HZ|inf|off",
        help="velocity from the differenced encoder positions through a low-pass of this cutoff",
    )
    g.add_argument("--noise-x", type=float, default=None, metavar="M", help="camera noise sigma per axis [m]")
    g.add_argument("--noise-seed", type=int, default=None, metavar="N", help="seed of the camera noise (0)")
    g.add_argument(
        "--delay", action=argparse.BooleanOptionalAction, default=None, help="one-sample computation delay of tau"
    )


def sensing_options(args: argparse.Namespace) -> dict[str, object]:
    """The sensing keys (annsym.sensing.TABLE_KEYS) the options set."""
    out: dict[str, object] = {}
    if args.sensing is not None:
        out["preset"] = args.sensing
    for key, value in (("encoder_counts", args.encoder_counts), ("velocity_cutoff", args.velocity_cutoff)):
        if value is None or value == "off":
            out.update({key: value} if value else {})
            continue
        try:
            numbers = tuple(float(v) for v in value.split(","))
        except ValueError:
            raise UserError(f"--{key.replace('_', '-')}: needs numbers or off, got {value!r}") from None
        out[key] = numbers if key == "encoder_counts" else numbers[0]
        if key == "velocity_cutoff" and len(numbers) != 1:
            raise UserError(f"--velocity-cutoff: one number [Hz], inf or off, got {value!r}")
    for key in ("encoder_rounding", "noise_x", "noise_seed", "delay"):
        if getattr(args, key) is not None:
            out[key] = getattr(args, key)
    return out


def check_options(args: argparse.Namespace) -> None:
    """Refuse options that the chosen mode or backend would silently ignore."""
    if args.mode == "continuous" and args.rate is not None:
        raise UserError("--rate: only used with --mode sampled (the continuous form has no controller rate)")
    if args.plant == "mujoco" and (args.mode != "sampled" or args.backend != "python"):
        raise UserError("--plant mujoco: runs the sampled controller in Python: use --mode sampled --backend python")
    if args.precision is not None and args.backend == "python":
        raise UserError("--precision: only used with --backend c or qemu (the python backend computes in double)")
    if args.target is not None and args.backend != "qemu":
        raise UserError("--target: only used with --backend qemu")
    if args.backend == "qemu":
        target = EMBEDDED_TARGETS[args.target or DEFAULT_TARGET]
        if args.precision is not None and args.precision not in target.precisions:
            raise UserError(
                f"--precision {args.precision}: --backend qemu runs the {' or '.join(target.precisions)} build on "
                f"the {target.name}" + (" (double: --target cortex-m7)" if args.precision == "double" else "")
            )


def _stopped(
    message: str,
    columns: list[str],
    rows: np.ndarray,
    config: SimulationConfig,
    scenario: Scenario,
    started: float,
    backend: str,
) -> SimulationDivergedError:
    """A :class:`SimulationDivergedError` carrying the rows another backend logged before it stopped."""
    import time

    from annsym.closed_loop import log_columns

    desc = scenario.robot
    columns = list(columns) or log_columns(desc.n, desc.m, desc.p)
    rows = rows if len(rows) else np.empty((0, len(columns)))
    result = SimulationResult.from_backend(columns, rows, config, scenario, time.perf_counter() - started, backend)
    result.diverged = message
    return SimulationDivergedError(message, result)


def run_backend(args: argparse.Namespace, config: SimulationConfig, scenario: Scenario) -> SimulationResult:
    """The run on ``args.backend``; a run that stops on a controller error or a non-finite
    signal raises :class:`SimulationDivergedError` with the rows logged before, whatever the
    backend; other failures of the C tools are :class:`UserError`."""
    if args.backend == "python":
        try:  # run() warned already
            return simulate(scenario, config, quiet=args.quiet, warn=False, plant=args.plant)
        except ImportError as exc:
            if args.plant != "mujoco":
                raise
            raise UserError(f"--plant mujoco: {exc}") from exc
    if config.mode != "sampled":
        raise UserError(f"--backend {args.backend} runs the sampled controller: add --mode sampled")
    rate = config.rate if config.rate is not None else scenario.params.sample_rate
    import time

    from codegen.embedded.toolchain import ToolchainError

    precision = args.precision or ("double" if args.backend == "c" else "float")
    target = args.target or DEFAULT_TARGET
    if args.backend == "c":
        backend = f"c-{precision}"
    else:  # the paper's Cortex-M4 run keeps its name
        backend = f"qemu-{precision}" if target == DEFAULT_TARGET else f"qemu-{target}-{precision}"
    started = time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp:
        if args.backend == "c":
            from codegen.host import ClosedLoopCError, run_closed_loop_c

            try:
                columns, rows = run_closed_loop_c(
                    config.duration, rate, precision, Path(tmp), config.log_period, scenario=scenario, quiet=args.quiet
                )
            except ClosedLoopCError as exc:
                message = exc.stderr.strip().splitlines()[-1] if exc.stderr.strip() else str(exc)
                message = message.removeprefix("annsym_example: ")
                if exc.returncode == 3 and "annsym_step" in message:
                    raise _stopped(
                        f"C closed loop stopped: {message}", exc.columns, exc.rows, config, scenario, started, backend
                    ) from exc
                raise UserError(
                    f"--backend c: the C closed loop failed (exit status {exc.returncode}): {message}"
                ) from exc
            except ToolchainError as exc:
                raise UserError(f"--backend c: {exc}") from exc
        else:
            from codegen.qemu import FirmwareError, FirmwareStoppedError, run_closed_loop_qemu

            try:
                columns, rows = run_closed_loop_qemu(
                    config.duration,
                    rate,
                    Path(tmp),
                    config.log_period,
                    scenario=scenario,
                    target=target,
                    precision=precision,
                    quiet=args.quiet,
                )
            except FirmwareStoppedError as exc:
                if exc.code < 0:
                    label = EMBEDDED_TARGETS[target].label
                    raise _stopped(
                        f"{label} closed loop {exc}", exc.columns, exc.rows, config, scenario, started, backend
                    ) from exc
                raise UserError(f"--backend qemu: the firmware {exc}") from exc
            except (FirmwareError, ToolchainError) as exc:
                raise UserError(f"--backend qemu: {exc}") from exc
    result = SimulationResult.from_backend(columns, rows, config, scenario, time.perf_counter() - started, backend)
    bad = ~np.all(np.isfinite(result.rows), axis=1)
    if bad.any():  # the backend printed non-finite values rather than stopping
        first = int(np.argmax(bad))
        message = f"{backend} closed loop diverged at t = {result.rows[first, 0]:.4f} s: a logged value is not finite"
        raise _stopped(message, columns, result.rows[:first], config, scenario, started, backend)
    return result


def run(args: argparse.Namespace) -> int:
    from annsym.dynamics import FrictionModel

    check_options(args)
    try:
        config = SimulationConfig(mode=args.mode, duration=args.duration, rate=args.rate)
    except SimulationError as exc:
        raise UserError(f"--{exc}") from exc
    friction = FrictionModel(viscous=not args.no_friction, coulomb=not args.no_friction)
    gain = 0.0 if args.no_disturbance else 1.0
    scenario = scenario_from_args(
        args, sensing_options(args), trajectory=args.trajectory, disturbance_gain=gain, friction=friction
    )
    if scenario.sensing.active and (args.mode != "sampled" or args.backend == "qemu" or args.plant != "symbolic"):
        raise UserError(
            f"sensing ({scenario.sensing.describe()}): needs --mode sampled, the python or c backend and the "
            "symbolic plant (the Cortex-M4 firmware and the MuJoCo plant have ideal sensors)"
        )
    check_log_size(scenario, config)  # refuse a log that would not fit in memory, before any work
    try:  # and a rate out of range, or a run estimated past the limits (annsym.budget)
        check_work(scenario, config, limits_from_args(args))
    except SimulationError as exc:
        setting = str(exc).split(":", 1)[0]
        raise UserError(f"--{exc}" if setting in ("rate", "duration") else str(exc)) from exc
    for msg in scenario_warnings(scenario, config):
        if not args.quiet:
            print(msg, file=sys.stderr)
    from sim.plots import figures_enabled, prestart

    figures = figures_enabled(not args.no_figures, quiet=args.quiet)
    if figures:
        prestart()  # matplotlib is imported by a worker while the simulation runs
    status = 0
    with staged_dir(args.out, "annsym simulate", force=args.force) as tmp:
        try:
            result = run_backend(args, config, scenario)
        except SimulationDivergedError as exc:
            result, status = exc.result, 1
            t_last = f" (last row t = {result.rows[-1, 0]:.4f} s)" if len(result.rows) else ""
            print(f"annsym: {exc}; wrote the {len(result.rows)} rows computed before{t_last}", file=sys.stderr)
        write_outputs(result, tmp, figures=figures)
        if args.plant == "mujoco" and figures:
            from sim.mujoco_frames import write_frame_strip

            write_frame_strip(result, tmp, quiet=args.quiet)  # where an offscreen renderer works
    out = args.out
    if not args.quiet:
        s = summary(result)
        drawn = figures and len(result.rows) > 1
        print(f"wrote {out}/trajectory.csv, summary.json" + (" and 3 figures" if drawn else ""))
        if s["final_e1_norm"] is not None:
            print(f"{tracking_line(s)}; max |tau|: {s['max_abs_tau']:.1f} N m; wall time {s['wall_time_s']:.2f} s")
    return status


def write_outputs(result: SimulationResult, out: Path, *, figures: bool = True) -> dict:
    """Write trajectory.csv, summary.json and (optionally, where matplotlib is installed) the
    figures into ``out``; the figure worker draws while the CSV is written."""
    from sim.plots import figures_enabled

    wait = None
    if figures_enabled(figures) and len(result.rows) > 1:
        from sim.plots import send_figures

        wait = send_figures(result, out)
    write_csv(out / "trajectory.csv", result)
    data = summary(result)
    write_summary(out / "summary.json", data)
    if wait is not None:
        wait()
    return data
