"""Closed-loop simulation of a :class:`annsym.scenario.Scenario` with the exported CasADi Functions.

:func:`simulate` rolls :class:`annsym.closed_loop.ClosedLoop` forward chunk by chunk: each
chunk is one compiled ``mapaccum`` Function (cached, see :mod:`sim.compiled`), so Python is
entered only once per chunk — which is also where progress is shown and divergence caught.
"""

from __future__ import annotations

import math
import sys
import time
from dataclasses import asdict, dataclass, field

import numpy as np

from annsym.closed_loop import PLANT_STEP, ClosedLoop, Timing, log_columns, plant_substeps
from annsym.params import ControllerParams
from annsym.registry import registry
from annsym.scenario import Scenario
from sim.compiled import compiled


class SimulationError(ValueError):
    """Invalid simulation settings (the message names the setting and the rule)."""


@dataclass(frozen=True)
class SimulationConfig:
    """How to simulate a scenario. Defaults reproduce Section 5 (continuous, 10 s).

    ``rate`` [Hz]: controller rate in sampled mode (None = the scenario's ``sample_rate``);
    ``continuous_step`` [s]: RK4 step of the continuous form **(choice)**; ``plant_step``
    [s]: largest plant RK4 sub-step between samples **(choice)**; ``log_period`` [s];
    ``chunk`` [s]: simulated time per compiled call (progress granularity).
    """

    mode: str = "continuous"
    duration: float = 10.0
    rate: float | None = None
    continuous_step: float = 2.5e-4
    plant_step: float = PLANT_STEP
    log_period: float = 1e-3
    chunk: float = 0.5

    def __post_init__(self) -> None:
        if self.mode not in ("continuous", "sampled"):
            raise SimulationError(f"mode: must be 'continuous' or 'sampled', got {self.mode!r}")
        for name in ("duration", "continuous_step", "plant_step", "log_period", "chunk"):
            value = getattr(self, name)
            if not (isinstance(value, int | float) and math.isfinite(value) and value > 0):
                raise SimulationError(f"{name}: must be a finite number > 0, got {value!r}")
        if self.rate is not None and not (math.isfinite(self.rate) and self.rate > 0):
            raise SimulationError(f"rate: must be a finite number > 0 Hz, got {self.rate!r}")

    def timing(self, params: ControllerParams) -> Timing:
        """The time discretisation: steps per log row rounded so rows fall on steps."""
        if self.mode == "continuous":
            dt, n_sub = self.continuous_step, 1
        else:
            dt = 1.0 / (self.rate if self.rate is not None else params.sample_rate)
            n_sub = plant_substeps(dt, self.plant_step)
        steps_per_log = max(1, round(self.log_period / dt))
        return Timing(self.mode, dt, n_sub, steps_per_log)


@dataclass
class SimulationResult:
    """Logged signals (``rows``: one row per log time, ``columns`` names) and run facts."""

    columns: list[str]
    rows: np.ndarray
    config: SimulationConfig
    scenario: Scenario
    timing: Timing
    wall_time_s: float
    compile_cached: bool
    backend: str = "python"
    diverged: str | None = None
    final_state: dict[str, np.ndarray] = field(default_factory=dict)
    extra: dict = field(default_factory=dict)

    @classmethod
    def from_backend(
        cls,
        columns: list[str],
        rows: np.ndarray,
        config: SimulationConfig,
        scenario: Scenario,
        wall_time_s: float,
        backend: str,
    ) -> SimulationResult:
        """Rows logged by another backend (the C or QEMU closed loop) on ``config``'s grid."""
        timing = config.timing(scenario.params)
        return cls(list(columns), np.asarray(rows), config, scenario, timing, wall_time_s, False, backend=backend)

    @property
    def params(self) -> ControllerParams:
        return self.scenario.params

    def column(self, name: str) -> np.ndarray:
        return self.rows[:, self.columns.index(name)]

    def block(self, prefix: str) -> np.ndarray:
        """All columns ``prefix_1 .. prefix_k`` as an (N, k) array."""
        idx = [
            i for i, c in enumerate(self.columns) if c.rsplit("_", 1)[0] == prefix and c[len(prefix) + 1 :].isdigit()
        ]
        return self.rows[:, idx]


class SimulationDivergedError(RuntimeError):
    """A signal went non-finite; ``result`` holds every row computed before."""

    def __init__(self, message: str, result: SimulationResult) -> None:
        super().__init__(message)
        self.result = result


def build_loop(scenario: Scenario, timing: Timing) -> ClosedLoop:
    """The closed loop of ``scenario`` with ``timing``, from the registry's Functions."""
    return registry(scenario).closed_loop(timing)


def _progress(done: float, total: float, started: float) -> None:
    if not sys.stderr.isatty() or time.perf_counter() - started < 1.0:
        return
    width = 30
    filled = int(width * done / total)
    sys.stderr.write(f"\rsimulating [{'#' * filled}{'.' * (width - filled)}] {done:5.1f}/{total:.1f} s")
    sys.stderr.flush()


def simulate(
    scenario: Scenario | None = None, config: SimulationConfig | None = None, *, quiet: bool = False
) -> SimulationResult:
    """Run the closed loop of ``scenario`` (None: the paper's) as ``config`` says; raises
    :class:`SimulationDivergedError` (with the partial result) if any logged signal becomes
    non-finite."""
    scenario = scenario if scenario is not None else Scenario()
    config = config or SimulationConfig()
    params = scenario.params
    started = time.perf_counter()
    timing = config.timing(params)
    n_total = max(1, round(config.duration / timing.log_period)) + 1  # rows at 0, Δ, ..., T
    n_chunk = max(1, min(n_total, round(config.chunk / timing.log_period)))
    spec = {
        "config": asdict(config) | {"duration": None},
        "timing": asdict(timing),
        "scenario": scenario.structure(),
        "n_chunk": n_chunk,
    }
    loop_cache: list[ClosedLoop] = []

    def loop() -> ClosedLoop:
        if not loop_cache:
            loop_cache.append(build_loop(scenario, timing))
        return loop_cache[0]

    rollout, cached = compiled("closed_loop_rollout", spec, lambda: loop().rollout(n_chunk), quiet=quiet)
    desc = scenario.robot
    columns = log_columns(desc.n, desc.m, desc.p)
    layout = ClosedLoop.layout_only(desc, params.N_h)
    X = pack_initial_state(scenario)
    P = pack_params(scenario)
    chunks: list[np.ndarray] = []
    n_done = 0
    diverged = None
    while n_done < n_total:
        X_end, rows = rollout(X, P)
        rows = np.array(rows).T[: n_total - n_done]
        bad = ~np.all(np.isfinite(rows), axis=1)
        if bad.any():
            first = int(np.argmax(bad))
            col = columns[int(np.argmax(~np.isfinite(rows[first])))]
            chunks.append(rows[:first])
            t_bad = timing.log_period * (n_done + first)
            diverged = f"simulation diverged at t = {t_bad:.4f} s: {col} is not finite"
            break
        chunks.append(rows)
        n_done += rows.shape[0]
        X = np.array(X_end).ravel()
        if not quiet:
            _progress(min(n_done * timing.log_period, config.duration), config.duration, started)
    if not quiet and sys.stderr.isatty() and time.perf_counter() - started >= 1.0:
        sys.stderr.write("\n")
    result = SimulationResult(
        columns,
        np.vstack(chunks) if chunks else np.empty((0, len(columns))),
        config,
        scenario,
        timing,
        time.perf_counter() - started,
        cached,
        diverged=diverged,
        final_state=layout.unpack_state(X) if diverged is None else {},
    )
    if diverged:
        raise SimulationDivergedError(diverged, result)
    return result


def pack_initial_state(scenario: Scenario) -> np.ndarray:
    """X(0): q(0) = ``scenario.q0``, q̇(0) = 0 (Section 5: q(0) = 0) and the adaptive estimates."""
    layout = ClosedLoop.layout_only(scenario.robot, scenario.n_hidden)
    x0 = scenario.initial_state()
    return layout.pack_state(0.0, x0["q"], x0["qd"], {k: x0[k] for k in layout.state_shapes})


def pack_params(scenario: Scenario) -> np.ndarray:
    """P: the runtime parameter vectors and the disturbance gain."""
    layout = ClosedLoop.layout_only(scenario.robot, scenario.n_hidden)
    return layout.pack_params(scenario.runtime_vectors(), scenario.disturbance_gain)
