"""``annsym study``: Monte-Carlo samples or a grid sweep of a scenario over an uncertainty set,
run by the compiled study engine on local worker processes or a Dask cluster."""

from __future__ import annotations

import argparse
import hashlib
import json
import math
import sys
import time
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from annsym.cli import (
    UserError,
    add_force_argument,
    add_scenario_arguments,
    limits_from_args,
    scenario_from_args,
    staged_dir,
)
from codegen.outdir import out_path
from sim.plots import figures_enabled

if TYPE_CHECKING:
    from codegen.outdir import OutputFolder

#: what ``annsym study`` writes into its folder (a rerun of the same study resumes from study.csv);
#: ``--sample INDEX`` writes ``sample-INDEX/``, an output folder of its own
STUDY_OUTPUTS = ("study.csv", "study.parquet", "summary.json", "summary.md", "fig_distributions.png", "fig_worst.png")


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--set",
        type=Path,
        default=None,
        metavar="FILE.toml",
        help="the uncertainty set (default: study/default_set.toml, the paper's scenario's)",
    )
    p.add_argument("--samples", type=int, default=None, metavar="N", help="Monte-Carlo samples (default: the set's)")
    p.add_argument(
        "--seed", dest="draw_seed", type=int, default=None, metavar="N", help="seed of the draws (default: the set's)"
    )
    p.add_argument("--grid", action="store_true", help="a grid sweep over the keys' grid = [...] values")
    p.add_argument("--duration", type=float, default=None, metavar="S", help="simulated time per sample [s]")
    p.add_argument("--settle", type=float, default=None, metavar="S", help="figures after t >= S [s] (default 1)")
    add_scenario_arguments(p, params=False)
    p.add_argument("--config", default=None, metavar="FILE.toml", help="controller parameters (paper key names)")
    p.add_argument("--trajectory", default=None, metavar="NAME|FILE.csv", help="the reference (as annsym simulate)")
    p.add_argument("--no-disturbance", action="store_true", help="switch tau_ed off")
    p.add_argument("--no-friction", action="store_true", help="plant without friction")
    p.add_argument("--workers", type=int, default=None, metavar="N", help="local engine processes (default: CPUs)")
    p.add_argument(
        "--scheduler", default=None, metavar="ADDRESS", help="run on a Dask cluster, e.g. tcp://10.0.0.5:8786"
    )
    p.add_argument(
        "--out",
        type=out_path,
        default=Path("out/study"),
        metavar="DIR",
        help="output folder: study.csv (resumed by a rerun of the same study; a folder of another study is refused), "
        "study.parquet, summary.json/.md, figures",
    )
    p.add_argument(
        "--sample",
        type=int,
        default=None,
        metavar="INDEX",
        help="instead of the study: run sample INDEX with annsym simulate's Python closed loop and write its "
        "trajectory.csv, summary.json and figures into DIR/sample-INDEX",
    )
    p.add_argument("--no-figures", action="store_true", help="skip the figures (and the worst sample's rerun)")
    add_force_argument(p)
    p.add_argument("--quiet", action="store_true", help="no progress or messages")


def study_identity(mode: str, seed: int | None, keys: dict, context: dict) -> str:
    """What makes two runs the same study (and a rerun a resume): the mode, the seed, the keys
    of the set and what every row depends on (:func:`study.run.context`); not the number of
    samples, so that a rerun with more samples adds rows. Readable, with a hash."""
    blob = json.dumps({"mode": mode, "seed": seed, "keys": keys, "context": context}, sort_keys=True, default=str)
    digest = hashlib.sha256(blob.encode()).hexdigest()[:16]
    return f"{mode}" + (f", seed {seed}" if seed is not None else "") + f", #{digest}"


def _check_out(out: Path, identity: str, force: bool) -> OutputFolder:
    """The study's output folder (:mod:`codegen.outdir`): new, empty or holding the same study
    (resumed), else refused unless ``force``. Nothing is written yet (:func:`_open_out`)."""
    from codegen.outdir import claim

    return claim(out, "annsym study", force=force, label="--out", identity=identity)


def _open_out(folder: OutputFolder) -> None:
    """Create and mark the study's folder: its files are listed in the marker before the study
    writes them, and none of them may be a link."""
    for name in STUDY_OUTPUTS:
        folder.check_target(name)
    folder.begin(STUDY_OUTPUTS)
    for name in STUDY_OUTPUTS:
        folder.target(name)


def run(args: argparse.Namespace) -> int:
    from annsym.dynamics import FrictionModel
    from study import run as runner
    from study import summary
    from study.sampling import grid, monte_carlo
    from study.uncertainty import DEFAULT_SET, load

    for option, value, rule in (
        ("--samples", args.samples, lambda v: v >= 1),
        ("--seed", args.draw_seed, lambda v: v >= 0),
        ("--duration", args.duration, lambda v: np.isfinite(v) and v > 0),
        ("--settle", args.settle, lambda v: np.isfinite(v) and v >= 0),
        ("--workers", args.workers, lambda v: v >= 1),
    ):
        if value is not None and not rule(value):
            raise UserError(f"{option}: out of range: {value}")
    if args.grid and (args.samples is not None or args.draw_seed is not None):
        raise UserError("--grid: a grid sweep has no --samples or --seed")
    friction = FrictionModel(viscous=not args.no_friction, coulomb=not args.no_friction)
    base = scenario_from_args(
        args, trajectory=args.trajectory, disturbance_gain=0.0 if args.no_disturbance else 1.0, friction=friction
    )
    set_path = args.set if args.set is not None else DEFAULT_SET
    uset = load(set_path, base)
    keys = {k.name: {"dist": k.dist, **k.params, "grid": k.grid} for k in uset.keys}
    settings = runner.StudySettings(
        duration=args.duration if args.duration is not None else uset.duration,
        settle_time=args.settle if args.settle is not None else uset.settle_time,
    )
    limits = limits_from_args(args)
    count = math.prod(len(k.grid) for k in uset.keys if k.grid) if args.grid else args.samples or uset.samples
    runner.check_count(base, count, settings, args.workers, limits)  # before the samples are drawn
    ctx = runner.context(base, settings)
    seed = args.draw_seed if args.draw_seed is not None else uset.seed
    samples = grid(uset, ctx) if args.grid else monte_carlo(uset, args.samples or uset.samples, seed, ctx)
    mode = "grid" if args.grid else "monte-carlo"
    folder = _check_out(args.out, study_identity(mode, None if args.grid else seed, keys, ctx), args.force)
    if args.sample is not None:
        return _one_sample(base, samples, settings, args)
    from codegen.compile import CompileError
    from study import engine

    timings: dict[str, float] = {}
    try:
        started = time.perf_counter()
        counts = runner.run_study(
            base,
            samples,
            settings,
            args.out / "study.csv",
            workers=args.workers,
            scheduler=args.scheduler,
            quiet=args.quiet,
            limits=limits,
            timings=timings,
            before_writing=lambda: _open_out(folder),
        )
    except (CompileError, engine.EngineError) as exc:
        raise UserError(f"the study engine failed: {exc}") from exc
    wall = time.perf_counter() - started - timings.get("build_s", 0.0)  # the figure is simulations per minute
    from study.table import write_parquet

    parquet = write_parquet(args.out / "study.csv", args.out / "study.parquet")
    info = {
        "scenario": base.description,
        "robot": base.robot.name,
        "set": str(set_path),
        "mode": mode,
        "seed": None if args.grid else seed,
        "duration_s": settings.duration,
        "settle_time_s": settings.settle_time,
        "keys": keys,
    }
    data = summary.summarize(args.out / "study.csv", info)
    figures = figures_enabled(not args.no_figures, quiet=args.quiet)
    if figures:
        from study import plots

        plots.distributions(args.out / "study.csv", args.out)
        data["worst_check"] = _worst(base, samples, settings, data, args.out, args.quiet)
    summary.write(args.out, data)
    folder.finish(STUDY_OUTPUTS, replace=False)  # names what else is in the folder
    if not args.quiet:
        rate = 60 * counts["run"] / wall if counts["run"] else 0.0
        files = "study.csv" + (", study.parquet" if parquet else "") + ", summary.json, summary.md"
        print(
            f"study: {counts['samples']} samples ({counts['skipped']} already in the table, {counts['run']} run in "
            f"{wall:.1f} s: {rate:.0f} simulations/min); diverged: {len(data['diverged'])}; wrote {args.out}/{files}"
            + (" and figures" if figures else ""),
        )
        s = data["figures"]["max_abs_e1_after"]
        if s is not None:
            print(
                f"max |e1| after {settings.settle_time:g} s: median {1e3 * s['median']:.3f} mm, "
                f"95 % {1e3 * s['p95']:.3f} mm, worst {1e3 * s['max']:.3f} mm (sample {s['worst_index']})"
            )
    return 0


def _one_sample(base, samples, settings, args: argparse.Namespace) -> int:  # noqa: ANN001
    """``--sample INDEX``: the sample's full run, as ``annsym simulate`` writes it."""
    from sim.cli import write_outputs
    from sim.simulate import simulate
    from study.keys import scenario_for

    found = [s for s in samples if s.index == args.sample]
    if not found:
        raise UserError(f"--sample: {args.sample} is not a sample of this study (0..{len(samples) - 1})")
    out = args.out / f"sample-{args.sample}"
    result = simulate(scenario_for(base, found[0].values), settings.config(), quiet=args.quiet)
    figures = figures_enabled(not args.no_figures, quiet=args.quiet)
    with staged_dir(out, "annsym study --sample", option="--sample", force=args.force) as tmp:
        write_outputs(result, tmp, figures=figures)
    if not args.quiet:
        print(f"wrote {out}/trajectory.csv, summary.json" + (" and 3 figures" if figures else ""))
    return 0


def _worst(base, samples, settings, data, out: Path, quiet: bool) -> str | None:  # noqa: ANN001
    """Rerun the worst sample (largest max |e1| after the transient) with ``annsym simulate``'s
    Python closed loop, plot it, and say how well its figures agree with the table."""
    from sim.simulate import SimulationDivergedError, simulate
    from study import metrics, plots
    from study.keys import scenario_for
    from study.table import read_table

    stats = data["figures"]["max_abs_e1_after"]
    if stats is None:
        return None
    index = stats["worst_index"]
    sample = next(s for s in samples if s.index == index)
    try:
        result = simulate(scenario_for(base, sample.values), settings.config(), quiet=quiet)
    except SimulationDivergedError as exc:
        return f"the worst sample {index} diverged when rerun by annsym simulate: {exc}"
    plots.worst(result, index, "max_abs_e1_after", out)
    header, rows = read_table(out / "study.csv")
    col = {name: k for k, name in enumerate(header)}
    line = next(r for r in rows if int(r[col["index"]]) == index)
    rerun = metrics.from_result(result, settings.settle_time)
    rel = max(
        abs(rerun[k] - float(line[col[k]])) / max(abs(rerun[k]), 1e-300)
        for k in metrics.FIGURES
        if k != "projection_acted"
    )
    if not quiet and rel > 1e-9:
        print(f"annsym: warning: the worst sample's rerun differs from its row by {rel:.2g} relative", file=sys.stderr)
    return (
        f"The worst sample ({index}) rerun by `annsym simulate`'s Python closed loop: "
        f"figures agree to {rel:.1e} relative."
    )
