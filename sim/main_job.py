"""``annsym run``: the main job, end to end.

1. generate the C code (into ``OUT/generated_c``; for the paper's scenario, the default,
   identical to the committed tree),
2. simulate the scenario (Section 5 by default; ``--robot`` and the other scenario options
   choose another) in Python, continuous and sampled,
3. run the generated C closed loop (double and float) and check it against the Python
   sampled run,
4. write figures, a ``summary.json`` and a ``report.md`` into ``OUT``.
"""

from __future__ import annotations

import argparse
import math
import shutil
import sys
import time
from pathlib import Path

import numpy as np

from annsym import strict_json
from annsym.cli import (
    UserError,
    add_force_argument,
    add_scenario_arguments,
    limits_from_args,
    scenario_from_args,
    staged_dir,
)
from codegen.outdir import out_path
from sim.cli import write_outputs
from sim.outputs import SETTLE_TIME_S
from sim.simulate import (
    SimulationConfig,
    SimulationDivergedError,
    SimulationError,
    SimulationResult,
    check_work,
    simulate,
)

#: The bounds below are the test suite's (tests/tolerances.py), applied to the full run.
#: C (double) against Python, sampled mode: τ and e1 relative to their largest magnitude.
C_DOUBLE_REL = 1e-9
#: C float against C double over the 10 s scenario: e1 [m] (CODEGEN_FLOAT_E1_ABS).
C_FLOAT_E1_ABS = 1e-5
#: QEMU (float controller and float plant, newlib) against the host C float controller with
#: the double plant: τ relative to max |τ| — the firmware-against-double bound
#: (EMBEDDED_TAU_FLOAT_DOUBLE_REL), since the plants differ in precision.
QEMU_TAU_REL = 3e-4


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--out",
        type=out_path,
        default=Path("out"),
        metavar="DIR",
        help="output folder (default out/): a new or empty folder, or one of an earlier run, whose files this run "
        "replaces; no other file (e.g. annsym simulate's out/simulate/) is touched",
    )
    add_force_argument(p)
    p.add_argument("--duration", type=float, default=10.0, metavar="S", help="simulated time [s] (default 10)")
    p.add_argument(
        "--qemu-seconds",
        type=float,
        default=1.0,
        metavar="S",
        help="simulated time of the Cortex-M4 run under QEMU (0: skip; skipped without the tools)",
    )
    add_scenario_arguments(p)


def max_rel_deviation(a: np.ndarray, b: np.ndarray) -> float:
    """max |a − b| / max |b| (b the reference)."""
    return float(np.max(np.abs(a - b)) / max(np.max(np.abs(b)), 1e-300))


def compare(c: SimulationResult, ref: SimulationResult) -> dict:
    n = min(len(c.rows), len(ref.rows))
    return {
        "rows_compared": n,
        "tau_max_rel": max_rel_deviation(c.block("tau")[:n], ref.block("tau")[:n]),
        "e1_max_rel": max_rel_deviation(c.block("e1")[:n], ref.block("e1")[:n]),
        "e1_max_abs_m": float(np.max(np.abs(c.block("e1")[:n] - ref.block("e1")[:n]))),
    }


def run(args: argparse.Namespace) -> int:
    if not (math.isfinite(args.duration) and args.duration > 0):
        raise UserError(f"--duration: must be a finite number > 0, got {args.duration!r}")
    if not (math.isfinite(args.qemu_seconds) and args.qemu_seconds >= 0):
        raise UserError(f"--qemu-seconds: must be a finite number >= 0 (0: skip), got {args.qemu_seconds!r}")
    scenario = scenario_from_args(args)
    limits = limits_from_args(args)
    for mode, duration in (("continuous", args.duration), ("sampled", args.duration), ("sampled", args.qemu_seconds)):
        if duration > 0:  # every run of the job within the limits, before any work (annsym.budget)
            try:
                check_work(scenario, SimulationConfig(mode=mode, duration=duration), limits)  # type: ignore[arg-type]
            except SimulationError as exc:
                raise UserError(str(exc)) from exc
    if scenario.sensing.active:  # type: ignore[attr-defined]
        raise UserError(
            "[sensing]: annsym run compares the backends with ideal sensors; "
            "use annsym simulate --mode sampled for the sensing options"
        )
    with staged_dir(args.out, "annsym run", force=args.force) as out:
        try:
            return _run(args, scenario, out)
        except SimulationDivergedError as exc:
            print(
                f"annsym: {exc}; the run stops here (its rows so far are in {args.out}/{exc.result.backend})",
                file=sys.stderr,
            )
            return 1


def _write_stopped(result: SimulationResult, out: Path) -> None:
    """The partial outputs of a diverged run, into its own folder."""
    folder = out / result.backend
    folder.mkdir(parents=True, exist_ok=True)
    write_outputs(result, folder)


def _run(args: argparse.Namespace, scenario: object, out: Path) -> int:
    """The main job's steps, written into the staging folder ``out``."""
    from annsym.scenario import Scenario

    assert isinstance(scenario, Scenario)
    started = time.perf_counter()
    params = scenario.params
    report: dict = {"steps": {}, "scenario": scenario.description, "derived_defaults": list(scenario.derived)}

    print("[1/4] generating C ...", flush=True)
    from codegen.generator import generate_all

    manifest = generate_all(out / "generated_c", scenario=scenario)
    report["steps"]["generate"] = {"out": str(args.out / "generated_c"), "content_hash": manifest.get("content_hash")}

    print(f"[2/4] simulating {scenario.description} in Python (continuous, sampled) ...", flush=True)
    runs = {}
    for mode in ("continuous", "sampled"):
        try:
            runs[mode] = simulate(scenario, SimulationConfig(mode=mode, duration=args.duration))
        except SimulationDivergedError as exc:
            exc.result.backend = f"python-{mode}"
            _write_stopped(exc.result, out)
            raise
        (out / f"python-{mode}").mkdir()
        report["steps"][f"python_{mode}"] = write_outputs(runs[mode], out / f"python-{mode}")

    print("[3/4] running the generated C closed loop (double, float) ...", flush=True)
    from codegen.host import ClosedLoopCError, run_closed_loop_c

    c_runs = {}
    for precision in ("double", "float"):
        cfg = SimulationConfig(mode="sampled", duration=args.duration)
        t0 = time.perf_counter()
        try:
            cols, rows = run_closed_loop_c(
                args.duration,
                params.sample_rate,
                precision,
                out / f"c-{precision}" / "build",
                cfg.log_period,
                scenario=scenario,
            )
        except ClosedLoopCError as exc:
            message = (exc.stderr.strip().splitlines() or [str(exc)])[-1].removeprefix("annsym_example: ")
            if exc.returncode != 3 or not len(exc.columns):
                raise UserError(f"the C closed loop failed (exit status {exc.returncode}): {message}") from exc
            partial = SimulationResult.from_backend(
                exc.columns, exc.rows, cfg, scenario, time.perf_counter() - t0, f"c-{precision}"
            )
            partial.diverged = message
            _write_stopped(partial, out)
            raise SimulationDivergedError(f"C closed loop ({precision}) stopped: {message}", partial) from exc
        c_runs[precision] = SimulationResult.from_backend(
            cols, rows, cfg, scenario, time.perf_counter() - t0, f"c-{precision}"
        )
        report["steps"][f"c_{precision}"] = write_outputs(c_runs[precision], out / f"c-{precision}")
    checks = {
        "c_double_vs_python": compare(c_runs["double"], runs["sampled"]),
        "c_float_vs_c_double": compare(c_runs["float"], c_runs["double"]),
    }
    checks["c_double_vs_python"]["passes"] = (
        max(checks["c_double_vs_python"]["tau_max_rel"], checks["c_double_vs_python"]["e1_max_rel"]) <= C_DOUBLE_REL
    )
    checks["c_float_vs_c_double"]["passes"] = checks["c_float_vs_c_double"]["e1_max_abs_m"] <= C_FLOAT_E1_ABS
    if args.qemu_seconds > 0 and shutil.which("qemu-system-arm") and shutil.which("arm-none-eabi-gcc"):
        print(f"[3b] the same controller on an emulated Cortex-M4 (QEMU, {args.qemu_seconds:g} s) ...", flush=True)
        from codegen.qemu import FirmwareError, FirmwareStoppedError, run_closed_loop_qemu

        cfg = SimulationConfig(mode="sampled", duration=args.qemu_seconds)
        t0 = time.perf_counter()
        try:
            cols, rows = run_closed_loop_qemu(
                args.qemu_seconds, params.sample_rate, out / "qemu" / "build", cfg.log_period, scenario=scenario
            )
        except FirmwareStoppedError as exc:
            if exc.code >= 0:
                raise UserError(f"the Cortex-M4 firmware {exc}") from exc
            partial = SimulationResult.from_backend(
                exc.columns, exc.rows, cfg, scenario, time.perf_counter() - t0, "qemu"
            )
            partial.diverged = str(exc)
            _write_stopped(partial, out)
            raise SimulationDivergedError(f"Cortex-M4 closed loop (QEMU) {exc}", partial) from exc
        except FirmwareError as exc:
            raise UserError(f"the Cortex-M4 closed loop (QEMU): {exc}") from exc
        qemu = SimulationResult.from_backend(cols, rows, cfg, scenario, time.perf_counter() - t0, "qemu-float")
        report["steps"]["qemu_float"] = write_outputs(qemu, out / "qemu")
        checks["qemu_float_vs_c_float"] = compare(qemu, c_runs["float"])
        checks["qemu_float_vs_c_float"]["passes"] = checks["qemu_float_vs_c_float"]["tau_max_rel"] <= QEMU_TAU_REL
    report["checks"] = checks

    print("[4/4] writing the report ...", flush=True)
    report["wall_time_s"] = time.perf_counter() - started
    strict_json.write(out / "summary.json", report)
    (out / "report.md").write_text(render_report(report))
    print((out / "report.md").read_text())
    ok = all(c["passes"] for c in checks.values())
    return 0 if ok else 1


#: the window of the tracking figures (sim.outputs.metrics_window)
WINDOW = f"t >= {SETTLE_TIME_S:g} s"


def _mm(value: float | None) -> str:
    """A length [m] in mm, or "–" where the run was too short to have it."""
    return "–" if value is None else f"{1e3 * value:.3f}"


def render_report(report: dict) -> str:
    s = report["steps"]
    lines = [
        "# annsym main job",
        "",
        f"Scenario: {report['scenario']}"
        + (f" (derived from the model: {', '.join(report['derived_defaults'])})" if report["derived_defaults"] else ""),
        "",
        f"Tracking over the window {WINDOW} (to the end of each run): e1 as the largest |e1_i| over the "
        "axes (per axis) and as its norm ‖e1‖; final: at the last row.",
        "",
        f"| run | simulated [s] | max abs e1 per axis, {WINDOW} [mm] | max norm e1, {WINDOW} [mm] "
        "| final abs e1 per axis (max) [mm] | final norm e1 [mm] | max abs tau [N m] | wall [s] |",
        "|---|---|---|---|---|---|---|---|",
    ]
    short = []
    for key in ("python_continuous", "python_sampled", "c_double", "c_float", "qemu_float"):
        if key not in s:
            continue
        r = s[key]
        mark = ""
        if r["metrics_window"]["too_short"]:
            short.append(f"{key}: {r['metrics_window']['note']}")
            mark = " *"
        lines.append(
            f"| {key}{mark} | {r['duration_s']:.1f} | {_mm(r['max_abs_e1_after_1s'])} | "
            f"{_mm(r['max_norm_e1_after_1s'])} | {_mm(r['final_max_abs_e1'])} | {_mm(r['final_e1_norm'])} | "
            f"{r['max_abs_tau']:.1f} | {r['wall_time_s']:.2f} |"
        )
    if short:
        lines += ["", "\\* too short for the window: " + "; ".join(short) + "."]
    lines += ["", "| check | tau max rel | e1 max rel | e1 max abs [m] | passes |", "|---|---|---|---|---|"]
    for name, c in report["checks"].items():
        lines.append(
            f"| {name} | {c['tau_max_rel']:.2e} | {c['e1_max_rel']:.2e} | {c['e1_max_abs_m']:.2e} | "
            f"{'yes' if c['passes'] else 'NO'} |"
        )
    lines += [
        "",
        "Figures: python-*/fig2_path.png, fig3_tracking_error.png, fig4_torques.png (and for c-*).",
        f"Total wall time: {report['wall_time_s']:.1f} s.",
        "",
    ]
    return "\n".join(lines)
