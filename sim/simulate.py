"""Closed-loop simulation of the paper's scenario with the exported CasADi Functions.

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
from annsym.controller import ControllerBuilder
from annsym.dynamics import FrictionModel
from annsym.params import ControllerParams
from annsym.robot import RobotModel
from annsym.robots import PUMA560
from annsym.trajectory import TRAJECTORIES, paper_disturbance
from sim.compiled import compiled


class SimulationError(ValueError):
    """Invalid simulation settings (the message names the setting and the rule)."""


@dataclass(frozen=True)
class SimulationConfig:
    """How to simulate. Defaults reproduce Section 5 (continuous, 10 s, line, τ_ed on).

    ``rate`` [Hz]: controller rate in sampled mode (None = ``ControllerParams.sample_rate``);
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
    trajectory: str = "line"
    disturbance: bool = True
    friction: bool = True
    coulomb_v_s: float = 0.01
    chunk: float = 0.5

    def __post_init__(self) -> None:
        if self.mode not in ("continuous", "sampled"):
            raise SimulationError(f"mode: must be 'continuous' or 'sampled', got {self.mode!r}")
        for name in ("duration", "continuous_step", "plant_step", "log_period", "chunk", "coulomb_v_s"):
            value = getattr(self, name)
            if not (isinstance(value, int | float) and math.isfinite(value) and value > 0):
                raise SimulationError(f"{name}: must be a finite number > 0, got {value!r}")
        if self.rate is not None and not (math.isfinite(self.rate) and self.rate > 0):
            raise SimulationError(f"rate: must be a finite number > 0 Hz, got {self.rate!r}")
        if self.trajectory not in TRAJECTORIES:
            raise SimulationError(f"trajectory: must be one of {sorted(TRAJECTORIES)}, got {self.trajectory!r}")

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
    params: ControllerParams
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
        params: ControllerParams,
        wall_time_s: float,
        backend: str,
    ) -> SimulationResult:
        """Rows logged by another backend (the C or QEMU closed loop) on ``config``'s grid."""
        return cls(
            list(columns), np.asarray(rows), config, params, config.timing(params), wall_time_s, False, backend=backend
        )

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


def build_loop(config: SimulationConfig, params: ControllerParams) -> ClosedLoop:
    friction = FrictionModel(viscous=config.friction, coulomb=config.friction, v_s=config.coulomb_v_s)
    robot = RobotModel(PUMA560, friction)
    builder = ControllerBuilder(robot, params.N_h)
    return ClosedLoop(robot, builder, TRAJECTORIES[config.trajectory](), paper_disturbance(), config.timing(params))


def _progress(done: float, total: float, started: float) -> None:
    if not sys.stderr.isatty() or time.perf_counter() - started < 1.0:
        return
    width = 30
    filled = int(width * done / total)
    sys.stderr.write(f"\rsimulating [{'#' * filled}{'.' * (width - filled)}] {done:5.1f}/{total:.1f} s")
    sys.stderr.flush()


def simulate(
    config: SimulationConfig | None = None, params: ControllerParams | None = None, *, quiet: bool = False
) -> SimulationResult:
    """Run the closed loop; raises :class:`SimulationDivergedError` (with the partial result) if
    any logged signal becomes non-finite."""
    config = config or SimulationConfig()
    params = params or ControllerParams()
    params.check_for(PUMA560)
    started = time.perf_counter()
    timing = config.timing(params)
    n_total = max(1, round(config.duration / timing.log_period)) + 1  # rows at 0, Δ, ..., T
    n_chunk = max(1, min(n_total, round(config.chunk / timing.log_period)))
    spec = {
        "config": asdict(config) | {"duration": None, "disturbance": None},
        "timing": asdict(timing),
        "N_h": params.N_h,
        "n_chunk": n_chunk,
    }
    loop_cache: list[ClosedLoop] = []

    def loop() -> ClosedLoop:
        if not loop_cache:
            loop_cache.append(build_loop(config, params))
        return loop_cache[0]

    rollout, cached = compiled("closed_loop_rollout", spec, lambda: loop().rollout(n_chunk), quiet=quiet)
    columns = log_columns(PUMA560.n, PUMA560.m, PUMA560.p)
    X = pack_initial_state(params)
    P = pack_params(params, config.disturbance)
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
        params,
        timing,
        time.perf_counter() - started,
        cached,
        diverged=diverged,
        final_state=ClosedLoop.layout_only(PUMA560, params.N_h).unpack_state(X) if diverged is None else {},
    )
    if diverged:
        raise SimulationDivergedError(diverged, result)
    return result


def pack_initial_state(params: ControllerParams) -> np.ndarray:
    """X(0): q(0) = q̇(0) = 0 (Section 5) and the adaptive estimates of ``params``."""
    layout = ClosedLoop.layout_only(PUMA560, params.N_h)
    return layout.pack_state(0.0, np.zeros(PUMA560.n), np.zeros(PUMA560.n), params.initial_state(PUMA560))


def pack_params(params: ControllerParams, disturbance: bool) -> np.ndarray:
    layout = ClosedLoop.layout_only(PUMA560, params.N_h)
    return layout.pack_params(params.runtime_vectors(PUMA560), 1.0 if disturbance else 0.0)
