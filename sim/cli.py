"""``annsym simulate``: the closed loop of a scenario (the paper's Section 5 by default), with the
Python, C or QEMU backend."""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

from annsym.cli import UserError, add_scenario_arguments, scenario_from_args
from annsym.scenario import Scenario
from sim.outputs import summary, write_csv, write_summary
from sim.simulate import (
    SimulationConfig,
    SimulationDivergedError,
    SimulationResult,
    check_log_size,
    simulate,
    warn_workspace,
)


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
        help="controller rate in sampled mode (default: the parameters' sample_rate)",
    )
    p.add_argument("--duration", type=float, default=10.0, metavar="S", help="simulated time [s] (default 10)")
    add_scenario_arguments(p)
    p.add_argument(
        "--trajectory",
        default=None,
        metavar="NAME|FILE.csv",
        help="one of the robot's trajectories (puma560: line, circle, line-back-and-forth; derived robots: "
        "circle, line; default: the robot's first) or a CSV file with columns t,xd_1..xd_m "
        "[,xd_dot_1..m[,xd_ddot_1..m]]",
    )
    p.add_argument("--no-disturbance", action="store_true", help="switch the paper's tau_ed off")
    p.add_argument("--no-friction", action="store_true", help="plant without friction")
    p.add_argument(
        "--backend",
        choices=("python", "c", "qemu"),
        default="python",
        help="python: compiled CasADi Functions; c: the generated C on the host; qemu: Cortex-M4 firmware",
    )
    p.add_argument("--precision", choices=("double", "float"), default="double", help="C backend precision")
    p.add_argument("--out", type=Path, default=Path("out/simulate"), metavar="DIR")
    p.add_argument("--no-figures", action="store_true", help="skip the PNG figures")
    p.add_argument("--quiet", action="store_true", help="no progress or messages")


def prepare_out_dir(path: Path) -> Path:
    try:
        path.mkdir(parents=True, exist_ok=True)
        probe = path / ".write-test"
        probe.write_text("")
        probe.unlink()
    except OSError as exc:
        raise UserError(f"--out: cannot write to {path}: {exc.strerror or exc}") from exc
    return path


def run_backend(args: argparse.Namespace, config: SimulationConfig, scenario: Scenario) -> SimulationResult:
    if args.backend == "python":
        return simulate(scenario, config, quiet=args.quiet)
    if config.mode != "sampled":
        raise UserError(f"--backend {args.backend} runs the sampled controller: add --mode sampled")
    rate = config.rate if config.rate is not None else scenario.params.sample_rate
    import time

    started = time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp:
        if args.backend == "c":
            from codegen.host import run_closed_loop_c

            columns, rows = run_closed_loop_c(
                config.duration,
                rate,
                args.precision,
                Path(tmp),
                config.log_period,
                scenario=scenario,
                quiet=args.quiet,
            )
        else:
            from codegen.qemu import run_closed_loop_qemu

            columns, rows = run_closed_loop_qemu(config.duration, rate, Path(tmp), config.log_period, scenario=scenario)
    backend = f"c-{args.precision}" if args.backend == "c" else "qemu-float"
    return SimulationResult.from_backend(columns, rows, config, scenario, time.perf_counter() - started, backend)


def run(args: argparse.Namespace) -> int:
    from annsym.dynamics import FrictionModel

    config = SimulationConfig(mode=args.mode, duration=args.duration, rate=args.rate)
    friction = FrictionModel(viscous=not args.no_friction, coulomb=not args.no_friction)
    gain = 0.0 if args.no_disturbance else 1.0
    scenario = scenario_from_args(args, trajectory=args.trajectory, disturbance_gain=gain, friction=friction)
    warn_rate(scenario, config, quiet=args.quiet)
    check_log_size(scenario, config)  # refuse a log that would not fit in memory, before any work
    warn_workspace(scenario, config, quiet=args.quiet)
    out = prepare_out_dir(args.out)
    if not args.no_figures:
        from sim.plots import prestart

        prestart()  # matplotlib is imported by a worker while the simulation runs
    status = 0
    try:
        result = run_backend(args, config, scenario)
    except SimulationDivergedError as exc:
        result, status = exc.result, 1
        print(f"annsym: {exc}; wrote the {len(result.rows)} rows computed before", file=sys.stderr)
    write_outputs(result, out, figures=not args.no_figures)
    if not args.quiet:
        s = summary(result)
        print(f"wrote {out}/trajectory.csv, summary.json" + ("" if args.no_figures else " and 3 figures"))
        if s["max_abs_e1_after_1s"] is not None:
            print(
                f"max |e1| for t >= 1 s: {1e3 * s['max_abs_e1_after_1s']:.3f} mm; "
                f"final |e1|: {1e3 * s['final_e1_norm']:.3f} mm; max |tau|: {s['max_abs_tau']:.1f} N m; "
                f"wall time {s['wall_time_s']:.2f} s"
            )
    return status


def warn_rate(scenario: Scenario, config: SimulationConfig, *, quiet: bool = False) -> None:
    """Warn (stderr) when the sampled controller's rate is below the sampled-stability limit
    of the held torque (SPEC §8, :meth:`annsym.scenario.Scenario.stability_rate`)."""
    if config.mode != "sampled" or quiet:
        return
    rate = config.rate if config.rate is not None else scenario.sample_rate
    limit = scenario.stability_rate()
    if rate < limit:
        print(
            f"annsym: warning: --rate {rate:g} Hz is below the sampled-stability limit {limit:.0f} Hz of "
            f"{scenario.robot.name} with these gains (T_s < 2 M_ii / (K2_i + 2 k_u delta_M^2 / epsilon)); "
            "expect torque chatter",
            file=sys.stderr,
        )


def write_outputs(result: SimulationResult, out: Path, *, figures: bool = True) -> dict:
    """Write trajectory.csv, summary.json and (optionally) the figures into ``out``."""
    write_csv(out / "trajectory.csv", result)
    data = summary(result)
    write_summary(out / "summary.json", data)
    if figures and len(result.rows) > 1:
        from sim.plots import write_figures

        write_figures(result, out)
    return data
