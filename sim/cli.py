"""``annsym simulate``: the closed loop of Section 5, with the Python, C or QEMU backend."""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

from annsym.cli import UserError
from annsym.params import ControllerParams, ParameterError
from annsym.robots import PUMA560
from annsym.trajectory import TRAJECTORIES
from sim.outputs import summary, write_csv, write_summary
from sim.simulate import SimulationConfig, SimulationDivergedError, SimulationResult, simulate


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
    p.add_argument(
        "--config",
        type=Path,
        default=None,
        metavar="FILE.toml",
        help="controller parameters (paper key names) overriding the paper's values",
    )
    p.add_argument(
        "--init",
        choices=("zero", "random"),
        default=None,
        help="initial weights: zero (paper) or random V1(0) within (29b)",
    )
    p.add_argument("--seed", type=int, default=None, help="seed of --init random")
    p.add_argument("--trajectory", choices=sorted(TRAJECTORIES), default="line")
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


def load_params(args: argparse.Namespace) -> ControllerParams:
    params = ControllerParams.from_toml(args.config) if args.config else ControllerParams()
    changes = {}
    if args.init is not None:
        changes["init"] = args.init
    if args.seed is not None:
        changes["seed"] = args.seed
    params = params.with_values(**changes) if changes else params
    params.initial_state(PUMA560)  # checks (28)-(29)
    return params


def prepare_out_dir(path: Path) -> Path:
    try:
        path.mkdir(parents=True, exist_ok=True)
        probe = path / ".write-test"
        probe.write_text("")
        probe.unlink()
    except OSError as exc:
        raise UserError(f"--out: cannot write to {path}: {exc.strerror or exc}") from exc
    return path


def run_backend(args: argparse.Namespace, config: SimulationConfig, params: ControllerParams) -> SimulationResult:
    if args.backend == "python":
        return simulate(config, params, quiet=args.quiet)
    if config.mode != "sampled":
        raise UserError(f"--backend {args.backend} runs the sampled controller: add --mode sampled")
    if args.trajectory != "line" or args.no_friction or (args.no_disturbance and args.backend == "c"):
        raise UserError(f"--backend {args.backend} runs the paper's scenario only (line, disturbance, friction)")
    rate = config.rate if config.rate is not None else params.sample_rate
    import time

    started = time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp:
        if args.backend == "c":
            from codegen.host import run_closed_loop_c

            columns, rows = run_closed_loop_c(
                config.duration, rate, args.precision, Path(tmp), config.log_period, params
            )
        else:
            from codegen.qemu import run_closed_loop_qemu

            columns, rows = run_closed_loop_qemu(
                config.duration, rate, Path(tmp), config.log_period, params=params, disturbance=config.disturbance
            )
    backend = f"c-{args.precision}" if args.backend == "c" else "qemu-float"
    return SimulationResult.from_backend(columns, rows, config, params, time.perf_counter() - started, backend)


def run(args: argparse.Namespace) -> int:
    try:
        config = SimulationConfig(
            mode=args.mode,
            duration=args.duration,
            rate=args.rate,
            trajectory=args.trajectory,
            disturbance=not args.no_disturbance,
            friction=not args.no_friction,
        )
        params = load_params(args)
    except ParameterError as exc:
        raise UserError(str(exc)) from exc
    out = prepare_out_dir(args.out)
    status = 0
    try:
        result = run_backend(args, config, params)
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


def write_outputs(result: SimulationResult, out: Path, *, figures: bool = True) -> dict:
    """Write trajectory.csv, summary.json and (optionally) the figures into ``out``."""
    write_csv(out / "trajectory.csv", result)
    data = summary(result)
    write_summary(out / "summary.json", data)
    if figures and len(result.rows) > 1:
        from sim.plots import write_figures

        write_figures(result, out)
    return data
