"""``annsym tune``: gains that minimise a stated cost over a small Monte-Carlo sample of an
uncertainty set, run by the study engine, written as a ``--config`` file.

The search space is two log-factors on the scenario's own gains (its preset's, derived, or
``--config``'s): ``a`` on K1 (every task axis) and ``b`` on the small-signal gain of the inner
loop — K2 and the robust term's slope 2 k_u δ_M1²/ε1 of (23) together (ε1 ÷ b), so that the
sampled-stability limit of SPEC §8 (:func:`annsym.defaults.coupled_stability_rate`) scales with
b exactly and the rate constraint is a bound: b ≤ rate / (RATE_MARGIN · limit).

Cost (to minimise) of a candidate: the 95th percentile over the samples of max ‖e1‖ for t ≥ the
set's settle time [m]; INFEASIBLE_COST · (1 + excess) when more than MAX_SATURATED_FRACTION of a
sample's logged rows were changed by an actuator limit (the torque limits are those of the
scenario: ``tau_max``, e.g. the derived effort limits), so that the search first meets the
constraint; DIVERGED_COST for a sample that diverged. The result is the best candidate that meets
the constraints; when none does within the budget nothing is written (exit status 2). The
optimiser is :func:`scipy.optimize.differential_evolution`: maintained, bounded, derivative free
and global — the cost is a percentile of simulated runs, with steps where a sample starts to
saturate or diverges, which gradient methods handle badly; with two variables a generation is a
handful of candidates, all run in one batch of engine processes.
It stops at the budget (wall clock, checked after every generation).
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from annsym.cli import UserError, add_scenario_arguments, scenario_from_args
from annsym.scenario import Scenario

#: the default uncertainty set of a tune (study/tune_set.toml)
TUNE_SET = Path(__file__).with_name("tune_set.toml")
#: the budget [s]: default, and the range accepted
DEFAULT_BUDGET_S = 120.0
MIN_BUDGET_S = 5.0
MAX_BUDGET_S = 4 * 3600.0
#: the largest number of Monte-Carlo samples per candidate
MAX_SAMPLES = 64
#: the search box of the log2-factors on K1 (a) and on the inner-loop gain (b)
LOG2_K1_BOUNDS = (-1.0, 3.0)
LOG2_GAIN_BOUNDS = (-3.0, 1.0)
#: the constraints: at most this fraction of a sample's logged rows changed by a limit; the
#: cost [m] of a candidate that saturates more (INFEASIBLE_COST · (1 + excess): worse than any
#: candidate that meets it, and less excess better) and of one with a diverged sample
MAX_SATURATED_FRACTION = 0.01
INFEASIBLE_COST = 1.0
DIVERGED_COST = 1e3
#: candidates of the shortest search: the start, the initial population (popsize 4 × 2
#: variables) and one generation; their work is checked against annsym.budget's limits first
LEAST_CANDIDATES = 17
#: the percentile of the cost [%]
PERCENTILE = 95.0
#: the first line of every file tune writes (the output-file rule: overwrite only these)
MARKER = "# annsym tune:"


@dataclass(frozen=True)
class Evaluation:
    """One candidate: its log2-factors, cost [m], p95 and worst max ‖e1‖ after the transient [m],
    the largest saturated fraction of a sample [-], and the number of diverged samples."""

    x: tuple[float, float]
    cost: float
    p95: float
    worst: float
    saturated: float
    diverged: int


def add_arguments(p: argparse.ArgumentParser) -> None:
    add_scenario_arguments(p)
    p.add_argument(
        "--set",
        type=Path,
        default=None,
        metavar="FILE.toml",
        help="the uncertainty set of the samples (default: study/tune_set.toml: ±5 %% lengths, friction, "
        "disturbance, q(0) offset)",
    )
    p.add_argument("--samples", type=int, default=None, metavar="N", help="samples per candidate (default: the set's)")
    p.add_argument(
        "--budget-s",
        type=float,
        default=DEFAULT_BUDGET_S,
        metavar="S",
        help=f"wall-clock budget [s] ({MIN_BUDGET_S:g} to {MAX_BUDGET_S:g}; default {DEFAULT_BUDGET_S:g})",
    )
    p.add_argument("--trajectory", default=None, metavar="NAME|FILE.csv", help="the reference (as annsym simulate)")
    p.add_argument("--workers", type=int, default=None, metavar="N", help="engine processes (default: CPUs, at most 2)")
    p.add_argument("--out", type=Path, required=True, metavar="FILE.toml", help="the --config file to write")
    p.add_argument("--force", action="store_true", help="overwrite --out even if annsym tune did not write it")
    p.add_argument("--quiet", action="store_true", help="no progress or table")


def check_budget(budget: float) -> float:
    """``--budget-s`` within [MIN_BUDGET_S, MAX_BUDGET_S] [s], else :class:`UserError`."""
    if not (math.isfinite(budget) and MIN_BUDGET_S <= budget <= MAX_BUDGET_S):
        raise UserError(f"--budget-s: must be between {MIN_BUDGET_S:g} and {MAX_BUDGET_S:g} s, got {budget:g}")
    return budget


def check_out(path: Path, force: bool) -> None:
    """The output-file rule: ``path`` may be new, or a file tune wrote (its first line is
    MARKER); anything else needs ``force``."""
    if path.is_dir():
        raise UserError(f"--out: {path} is a directory; give a file name (e.g. tuned.toml)")
    if path.exists() and not force:
        try:
            first = path.read_text(errors="replace").splitlines()[:1]
        except OSError as exc:
            raise UserError(f"--out: cannot read {path}: {exc.strerror or exc}") from exc
        if not first or not first[0].startswith(MARKER):
            raise UserError(f"--out: {path} exists and was not written by annsym tune; choose another name or --force")


def candidate(base: Scenario, x: tuple[float, float]) -> Scenario:
    """``base`` with K1 × 2^a and the inner loop's gain × 2^b (K2 × 2^b, ε1 ÷ 2^b)."""
    a, b = x
    vec = base.runtime_vectors()
    return base.with_params(
        K1=tuple(float(v) for v in vec["K1"] * 2.0**a),
        K2=tuple(float(v) for v in vec["K2"] * 2.0**b),
        epsilon=float(base.params.epsilon / 2.0**b),
    )


def gain_bound(base: Scenario) -> float:
    """The largest log2-factor b on the inner loop's gain that keeps the rate RATE_MARGIN times
    above the coupled sampled-stability limit (:func:`annsym.defaults.coupled_stability_rate`)."""
    from annsym import defaults

    p, vec = base.params, base.runtime_vectors()
    limit = defaults.coupled_stability_rate(base.model, vec["K2"], p.delta_M, p.epsilon, p.k_u)
    return float(np.log2(p.sample_rate / (defaults.RATE_MARGIN * limit)))


class Objective:
    """The cost of candidates (module docstring), each over the same samples, run by the study
    engine of ``base``'s structure (gains are runtime values: built once)."""

    def __init__(self, base: Scenario, samples: list, settings: object, workers: int) -> None:
        from study import engine

        self.base, self.samples, self.settings, self.workers = base, samples, settings, workers
        self.exe = engine.build(base)
        self.layout = engine.layout(base)
        self.history: list[Evaluation] = []

    def evaluate(self, xs: np.ndarray) -> list[Evaluation]:
        """The candidates ``xs`` (k × 2 log2-factors), run as one batch."""
        from study import engine
        from study.run import record

        records, n_rows = [], []
        for x in xs:
            scenario = candidate(self.base, (float(x[0]), float(x[1])))
            for sample in self.samples:
                rec, _ = record(scenario, sample, self.settings)
                records.append(rec)
                n_rows.append(rec[1])
        records = np.vstack(records)
        chunks = np.array_split(np.arange(len(records)), max(1, min(self.workers, len(records))))
        with ThreadPoolExecutor(max_workers=len(chunks)) as pool:
            outs = list(pool.map(lambda idx: engine.run_records(self.exe, self.layout, records[idx]), chunks))
        out = np.vstack(outs)
        per = len(self.samples)
        result = []
        for k, x in enumerate(xs):
            rows = [self.layout.unpack(out[k * per + j]) for j in range(per)]
            result.append(self._reduce((float(x[0]), float(x[1])), rows, n_rows[k * per : (k + 1) * per]))
        self.history.extend(result)
        return result

    def _reduce(self, x: tuple[float, float], rows: list[dict], n_rows: list[float]) -> Evaluation:
        diverged = sum(int(r["status"]) != 0 or not math.isfinite(float(r["max_e1_norm_late"])) for r in rows)
        e1 = np.array([float(r["max_e1_norm_late"]) if int(r["status"]) == 0 else DIVERGED_COST for r in rows])
        e1 = np.where(np.isfinite(e1), e1, DIVERGED_COST)
        saturated = max(float(r["saturated_rows"]) / max(n, 1.0) for r, n in zip(rows, n_rows, strict=True))
        p95 = float(np.percentile(e1, PERCENTILE))
        excess = max(0.0, saturated - MAX_SATURATED_FRACTION)
        cost = DIVERGED_COST if diverged else (INFEASIBLE_COST * (1.0 + excess) if excess > 0 else p95)
        return Evaluation(x, cost, p95, float(np.max(e1)), saturated, diverged)

    def __call__(self, xs: np.ndarray) -> np.ndarray:
        """scipy's vectorised objective: ``xs`` is 2 × k."""
        return np.array([e.cost for e in self.evaluate(np.atleast_2d(xs.T))])


def feasible(e: Evaluation) -> bool:
    """No sample diverged and none saturated more than MAX_SATURATED_FRACTION of its rows."""
    return e.diverged == 0 and e.saturated <= MAX_SATURATED_FRACTION


def best_feasible(history: list[Evaluation]) -> Evaluation:
    """The candidate of least p95 among the feasible ones (:func:`feasible`); of least cost when
    none is."""
    ok = [e for e in history if feasible(e)]
    return min(ok, key=lambda e: e.p95) if ok else min(history, key=lambda e: e.cost)


def optimise(
    objective: Objective, bounds: list[tuple[float, float]], budget: float, quiet: bool, started: float
) -> Evaluation:
    """Differential evolution over ``bounds`` from the scenario's own gains (x = 0), stopped so
    that the run begun at ``started`` (``time.perf_counter()``) ends within ``budget`` [s];
    returns the best candidate evaluated."""
    from scipy.optimize import differential_evolution

    generation = [0]
    first = time.perf_counter()

    def best() -> Evaluation:
        return best_feasible(objective.history)

    def callback(intermediate_result: object) -> bool:
        del intermediate_result  # the best is in objective.history (the budget may stop mid-way)
        generation[0] += 1
        b = best()
        elapsed = time.perf_counter() - started
        if not quiet:
            print(
                f"tune: generation {generation[0]}, {len(objective.history)} candidates, {elapsed:.0f} s: best "
                f"p95 max|e1| {1e3 * b.p95:.3f} mm (K1 x{2 ** b.x[0]:.2f}, gain x{2 ** b.x[1]:.2f}, "
                f"saturated {100 * b.saturated:.2f} %)",
                file=sys.stderr,
                flush=True,
            )
        # stop when one more generation would likely overrun the budget
        per_generation = (time.perf_counter() - first) / generation[0]
        return elapsed + per_generation > budget

    differential_evolution(
        objective,
        bounds,
        x0=np.zeros(len(bounds)),
        popsize=4,
        maxiter=1000,
        tol=1e-3,
        seed=0,
        polish=False,
        init="sobol",
        vectorized=True,
        updating="deferred",
        callback=callback,
    )
    return best()


def write_config(path: Path, tuned: Scenario, before: Evaluation, after: Evaluation, reach: float) -> None:
    """The ``--config`` TOML of the tuned gains (K1, K2, epsilon, and the parameters that make the
    file mean the same on top of any defaults), written atomically, MARKER first."""
    p = tuned.params
    vec = tuned.runtime_vectors()

    def vector(v: np.ndarray) -> str:
        return "[" + ", ".join(repr(float(x)) for x in v) + "]"

    lines = [
        f"{MARKER} {tuned.robot.name}; cost = p{PERCENTILE:g} of max |e1| after the transient",
        f"# before {1e3 * before.p95:.4g} mm ({100 * before.p95 / reach:.3g} % of the reach {reach:.4g} m), "
        f"after {1e3 * after.p95:.4g} mm ({100 * after.p95 / reach:.3g} %)",
        f"K1 = {vector(vec['K1'])}",
        f"K2 = {vector(vec['K2'])}",
        f"epsilon = {float(p.epsilon)!r}",
        f"delta_M = {float(p.delta_M)!r}",
        f"sample_rate = {float(p.sample_rate)!r}",
    ]
    if isinstance(p.tau_max, str):
        lines.append(f'tau_max = "{p.tau_max}"')
    elif np.all(np.isfinite(vec["tau_max"])):
        lines.append(f"tau_max = {vector(vec['tau_max'])}")
    tmp = path.with_name(f".{path.name}.partial")
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp.write_text("\n".join(lines) + "\n")
    os.replace(tmp, path)


def table(before: Evaluation, after: Evaluation, reach: float, base: Scenario, tuned: Scenario) -> str:
    """The before/after table (markdown)."""
    rows = [
        "| | K1 [1/s] | K2 (largest) [N m s/rad] | p95 max ‖e1‖ [mm] | % of reach | worst [mm] | saturated "
        "| diverged |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for name, ev, sc in (("before", before, base), ("after", after, tuned)):
        vec = sc.runtime_vectors()
        rows.append(
            f"| {name} | {float(np.max(vec['K1'])):.4g} | {float(np.max(vec['K2'])):.4g} | {1e3 * ev.p95:.3f} | "
            f"{100 * ev.p95 / reach:.3f} | {1e3 * ev.worst:.3f} | {100 * ev.saturated:.2f} % | {ev.diverged} |"
        )
    return "\n".join(rows)


def run(args: argparse.Namespace) -> int:
    from annsym import defaults
    from study.run import StudySettings
    from study.sampling import monte_carlo
    from study.uncertainty import load

    started = time.perf_counter()
    budget = check_budget(args.budget_s)
    check_out(args.out, args.force)
    if args.samples is not None and not 1 <= args.samples <= MAX_SAMPLES:
        raise UserError(f"--samples: must be between 1 and {MAX_SAMPLES}, got {args.samples}")
    if args.workers is not None and args.workers < 1:
        raise UserError(f"--workers: must be >= 1, got {args.workers}")
    base = scenario_from_args(args, trajectory=args.trajectory)
    uset = load(args.set if args.set is not None else TUNE_SET, base)
    settings = StudySettings(duration=uset.duration, settle_time=uset.settle_time)
    count = args.samples or uset.samples
    if count > MAX_SAMPLES:
        raise UserError(f"--set: samples = {count} exceeds {MAX_SAMPLES} per candidate; pass --samples")
    samples = monte_carlo(uset, count, uset.seed, {})
    workers = args.workers or min(2, os.cpu_count() or 1)
    reach = defaults.chain_reach(base.model)
    b_max = min(LOG2_GAIN_BOUNDS[1], gain_bound(base))
    if b_max <= LOG2_GAIN_BOUNDS[0]:
        raise UserError(
            f"the scenario's rate {base.sample_rate:g} Hz leaves no room for its gains (SPEC §8 margin "
            f"{defaults.RATE_MARGIN:g}); raise sample_rate"
        )
    from codegen.compile import CompileError
    from study import engine
    from study.run import check_count

    check_count(base, LEAST_CANDIDATES * count, settings, workers)  # annsym.budget's limits, before any work
    try:
        objective = Objective(base, samples, settings, workers)
        if not args.quiet:
            print(
                f"tune: {base.robot.name}, {count} samples of {uset.source} per candidate, "
                f"{settings.duration:g} s each, cost p{PERCENTILE:g} of max ‖e1‖ for t >= {settings.settle_time:g} s; "
                f"budget {budget:g} s",
                file=sys.stderr,
            )
        before = objective.evaluate(np.zeros((1, 2)))[0]
        after = optimise(objective, [LOG2_K1_BOUNDS, (LOG2_GAIN_BOUNDS[0], b_max)], budget, args.quiet, started)
    except (CompileError, engine.EngineError) as exc:
        raise UserError(f"the study engine failed: {exc}") from exc
    except KeyboardInterrupt:
        engine.stop_all()  # the running engines end now; nothing is written
        raise
    if not feasible(after):
        if not args.quiet:
            print(table(before, after, reach, base, candidate(base, after.x)))
        raise UserError(
            f"no candidate met the constraints within {budget:g} s (at most {100 * MAX_SATURATED_FRACTION:g} % of "
            f"the rows saturated, none diverged): the best saturated {100 * after.saturated:.2f} %; nothing written "
            "(raise --budget-s, or start from other gains with --config)"
        )
    tuned = candidate(base, after.x)
    write_config(args.out, tuned, before, after, reach)
    if not args.quiet:
        print(table(before, after, reach, base, tuned))
        print(f"wrote {args.out} (use it with --config {args.out})")
    return 0


__all__ = ["Evaluation", "Objective", "candidate", "check_budget", "check_out", "gain_bound", "run"]
