"""Running a study: samples -> engine records -> worker threads (local) or Dask tasks -> table.

Locally, ``workers`` threads each feed batches of samples to their own engine process (the
C program does the work; the threads only wait on pipes). With a Dask scheduler address the
same batches are tasks (:func:`study.engine.run_batch`) on the cluster's workers, which
build the engine for the scenario once each; the rows, and so the table, are the same.
"""

from __future__ import annotations

import dataclasses
import math
import os
import time
from collections.abc import Callable, Iterator
from concurrent.futures import ThreadPoolExecutor, as_completed
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from annsym import budget, defaults
from annsym.budget import Limits
from annsym.scenario import Scenario
from codegen.progress import progress
from sim.simulate import SimulationConfig
from study import engine, metrics
from study.keys import changes_for
from study.sampling import Sample
from study.table import LEAD, TableWriter, read_rows

#: status codes of the engine (driver.c) beside annsym_step's negative codes
NONFINITE_PLANT = -100


@dataclass(frozen=True)
class StudySettings:
    """``duration`` [s] per sample, ``settle_time`` [s] of the figures, ``log_period`` [s] of
    the rows the figures read (as ``annsym simulate``'s log)."""

    duration: float = 10.0
    settle_time: float = 1.0
    log_period: float = 1e-3

    def config(self) -> SimulationConfig:
        """The ``annsym simulate`` settings a sample corresponds to."""
        return SimulationConfig(mode="sampled", duration=self.duration, log_period=self.log_period)


def context(base: Scenario, settings: StudySettings) -> dict[str, Any]:
    """What a row depends on besides its inputs (part of every input hash)."""
    return {
        "structure": base.structure(),
        "params": base.params.to_dict(),
        "q0": list(base.q0),
        "disturbance_gain": base.disturbance_gain,
        "settings": [settings.duration, settings.settle_time, settings.log_period],
    }


def record(base: Scenario, sample: Sample, settings: StudySettings) -> tuple[np.ndarray, Scenario]:
    """The engine's input record of ``sample`` (see driver.c) and the sample's scenario."""
    from codegen.embedded.plant import params_vector

    try:
        changes = changes_for(base, sample.values)
        scenario = changes.scenario(keep_disturbance=False)
    except ValueError as exc:  # a drawn value the scenario refuses (e.g. a gain scaled below 0)
        raise ValueError(f"sample {sample.index} of the set (keys {', '.join(sorted(sample.values))}): {exc}") from exc
    config = settings.config()
    # the plant step of the base's model with the sample's friction (a payload only adds
    # inertia; the model of every sample is not built)
    step = config.plant_step_for(base, float(np.max(changes.friction_scale)))
    _check_rate(base, scenario, sample.index, step)
    timing = config.timing_of(scenario.sample_rate, step)
    n_rows = max(1, round(config.duration / timing.log_period)) + 1  # as sim.simulate.simulate
    head = [sample.index, n_rows, timing.steps_per_log, timing.n_sub, timing.dt, changes.disturbance_gain]
    head.append(settings.settle_time)
    rec = np.concatenate([head, scenario.q0, changes.theta(), params_vector(scenario.params, scenario)])
    return rec, scenario


def _check_rate(base: Scenario, scenario: Scenario, index: int, plant_step: float) -> None:
    """Refuse a sample's controller rate out of :func:`annsym.budget.check_rate`'s range (the
    sampled-stability limit of the sample's gains on the base's arm: the inertia bounds are
    computed once)."""
    p = scenario.params
    rate = p.sample_rate
    K2 = p.runtime_vectors(base.robot)["K2"]
    limit = defaults.stability_rate(base.model, K2, p.delta_M, p.epsilon, p.k_u)
    try:
        budget.check_rate(rate, limit, plant_step, "sample_rate", base.robot.name)
        budget.check_trajectory_rate(rate, base.trajectory, "sample_rate")
    except budget.BudgetError as exc:
        raise budget.BudgetError(f"sample {index} of the set: {exc}") from None


def estimate(base: Scenario, records: list[np.ndarray], settings: StudySettings, workers: int) -> budget.Estimate:
    """The memory and time of running ``records`` (:func:`record`) on ``workers`` engines."""
    from sim.simulate import run_size

    size = run_size(base, settings.config())
    seconds = 0.0
    for rec in records:
        n_rows, steps_per_log, n_sub = int(rec[1]), int(rec[2]), int(rec[3])
        seconds += (n_rows - 1) * steps_per_log * dataclasses.replace(size, n_sub=n_sub).step_seconds()
    return budget.study(size, len(records), seconds, workers)


def check_count(
    base: Scenario, count: int, settings: StudySettings, workers: int | None, limits: Limits | None = None
) -> None:
    """Before the samples are drawn: refuse a study of ``count`` samples at the base's rate whose
    estimate exceeds ``limits`` (:class:`annsym.budget.BudgetError`); :func:`run_study` checks
    the drawn samples' own rates again."""
    from sim.simulate import run_size

    size = run_size(base, settings.config())
    seconds = count * size.steps() * size.step_seconds()
    estimate = budget.study(size, count, seconds, workers or os.cpu_count() or 1)
    budget.check(estimate, limits or Limits.from_env(), f"a study of {count} samples")


def columns(samples: list[Sample]) -> list[str]:
    """The table header: the lead columns, the inputs of the samples, the figures."""
    inputs = list(samples[0].columns()) if samples else []
    return [*LEAD, *inputs, *metrics.FIGURES]


def row(sample: Sample, scenario: Scenario, fields: dict[str, Any]) -> dict[str, object]:
    """One table row from the engine's output record."""
    status = int(fields["status"])
    figures = metrics.from_engine(fields, scenario)
    if status != 0:
        what = "plant state not finite" if status == NONFINITE_PLANT else f"annsym_step error {status}"
        figures = dict.fromkeys(figures, math.nan)
        text = f"diverged: {what} after t = {float(fields['t_stop']):.6g} s"
    else:
        text = "ok"
    return {"index": sample.index, "digest": sample.digest, "status": text, "t_stop": float(fields["t_stop"])} | (
        sample.columns() | figures
    )


def batches(items: list[Any], workers: int, largest: int = 8) -> Iterator[list[Any]]:
    """Batches of ``items``: about four per worker (so that progress and an interruption
    lose little), at most ``largest`` samples each."""
    size = max(1, min(largest, math.ceil(len(items) / max(1, 4 * workers))))
    for k in range(0, len(items), size):
        yield items[k : k + size]


def run_study(
    base: Scenario,
    samples: list[Sample],
    settings: StudySettings,
    table: Path,
    *,
    workers: int | None = None,
    scheduler: str | None = None,
    quiet: bool = False,
    limits: Limits | None = None,
    timings: dict[str, float] | None = None,
    before_writing: Callable[[], object] | None = None,
) -> dict[str, int]:
    """Run every sample not yet in ``table`` (same index and input hash) and append its row;
    returns counts {"samples", "skipped", "run"}. ``workers``: local engine processes (default:
    the CPUs); ``scheduler``: a Dask scheduler address (then the cluster's workers run them).
    Before any work every sample's rate is checked and (locally) the study's time estimated
    against ``limits`` (:mod:`annsym.budget`): a :class:`annsym.budget.BudgetError`. ``timings``
    receives ``build_s``, the seconds spent building the engine. ``before_writing`` is called once
    every check has passed and the engine is built, before the table is first written (the CLI
    creates and marks its output folder there, so that a refused study leaves no folder)."""
    cols = columns(samples)
    existing = read_rows(table, cols)
    digests = {s.index: s.digest for s in samples}
    kept = {i: line for i, (d, line) in existing.items() if digests.get(i) == d}
    todo = [s for s in samples if s.index not in kept]
    prepared = [(s, *record(base, s, settings)) for s in todo]  # bad drawn values fail here, before any work
    workers = workers or os.cpu_count() or 1
    build_s = 0.0
    if scheduler is None:  # a cluster's size is its own: the estimate is for local workers
        budget.check(
            estimate(base, [rec for _, rec, _ in prepared], settings, workers),
            limits or Limits.from_env(),
            "this study",
        )
        started = time.perf_counter()
        engine.build(base, quiet=quiet)  # before the clock of simulations per minute
        build_s = time.perf_counter() - started
    if before_writing is not None:
        before_writing()
    writer = TableWriter(table, cols, kept.items())
    lay = engine.layout(base)
    try:
        with progress(len(samples), "study", "sample", quiet=quiet) as bar:
            bar.update(len(kept))

            def done(group: list[tuple[Sample, np.ndarray, Scenario]], out: np.ndarray) -> None:
                for (sample, _, scenario), rec_out in zip(group, out, strict=True):
                    writer.add(sample.index, row(sample, scenario, lay.unpack(rec_out)))
                bar.update(len(group))

            if todo:
                groups = list(batches(prepared, workers))
                if scheduler:
                    _run_dask(base, groups, scheduler, done)
                else:
                    _run_local(base, groups, workers, quiet, done)
    finally:
        writer.finish()
    if timings is not None:
        timings["build_s"] = build_s
    return {"samples": len(samples), "skipped": len(kept), "run": len(todo)}


Done = Callable[[list[tuple[Sample, np.ndarray, Scenario]], np.ndarray], None]


def _stack(group: list[tuple[Sample, np.ndarray, Scenario]]) -> np.ndarray:
    return np.vstack([rec for _, rec, _ in group])


def _run_local(base: Scenario, groups: list, workers: int, quiet: bool, done: Done) -> None:
    """The batches on ``workers`` threads, each feeding an engine process. An interruption
    (Ctrl-C, SIGTERM, an error) cancels the pending batches and kills the running engines at
    once; the rows already done are kept."""
    exe = engine.build(base, quiet=quiet)
    lay = engine.layout(base)
    engine.start_all()
    pool = ThreadPoolExecutor(max_workers=workers)
    try:
        futures = {pool.submit(engine.run_records, exe, lay, _stack(g)): g for g in groups}
        for fut in as_completed(futures):
            done(futures[fut], fut.result())
    except BaseException:
        pool.shutdown(wait=False, cancel_futures=True)
        engine.stop_all()
        raise
    finally:
        pool.shutdown(wait=True)  # quick: nothing pending, the engines done or killed


def _run_dask(base: Scenario, groups: list, address: str, done: Done) -> None:
    try:
        from distributed import Client
        from distributed import as_completed as dask_completed
    except ImportError as exc:
        raise ValueError("--scheduler: needs dask.distributed (pip install dask distributed)") from exc
    try:
        client = Client(address, timeout="10s")
    except OSError as exc:
        raise ValueError(f"--scheduler: cannot reach the Dask scheduler at {address}: {exc}") from exc
    try:
        scattered = client.scatter(base, broadcast=True)
        futures = {client.submit(engine.run_batch, scattered, _stack(g), pure=False): i for i, g in enumerate(groups)}
        for fut in dask_completed(futures):
            try:
                out = fut.result()
            except Exception as exc:  # a task's failure, raised here by the client
                first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
                raise ValueError(
                    f"--scheduler: a study task failed on the cluster ({type(exc).__name__}: {first}); "
                    "the scheduler and every worker need this package installed"
                ) from exc
            done(groups[futures[fut]], out)
    finally:
        client.close()


__all__ = ["StudySettings", "batches", "columns", "context", "record", "row", "run_study"]
