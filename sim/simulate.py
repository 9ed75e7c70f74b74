"""Closed-loop simulation of a :class:`annsym.scenario.Scenario` with the exported CasADi Functions.

:func:`simulate` rolls :class:`annsym.closed_loop.ClosedLoop` forward chunk by chunk: each
chunk is one compiled ``mapaccum`` Function (cached, see :mod:`sim.compiled`), so Python is
entered only once per chunk — which is also where progress is shown and divergence caught.
"""

from __future__ import annotations

import math
import numbers
import os
import time
import warnings
from dataclasses import asdict, dataclass, field
from functools import cache

import numpy as np

from annsym import budget
from annsym.budget import Limits
from annsym.closed_loop import PLANT_STEP, ClosedLoop, Timing, log_columns, plant_step_for, plant_substeps
from annsym.params import ControllerParams
from annsym.registry import registry
from annsym.scenario import Scenario
from annsym.sensing import initial_state as sensing_initial_state
from annsym.sensing import sensing_columns
from codegen.progress import progress
from sim.compiled import compiled


class SimulationError(ValueError):
    """Invalid simulation settings (the message names the setting and the rule)."""


def check_positive(name: str, value: object, unit: str = "") -> None:
    """``value`` is a finite number > 0 (not a bool, not a string), else SimulationError
    naming the setting ``name``."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real) or not math.isfinite(value) or value <= 0:
        raise SimulationError(f"{name}: must be a finite number > 0{' ' + unit if unit else ''}, got {value!r}")


@dataclass(frozen=True)
class SimulationConfig:
    """How to simulate a scenario. Defaults reproduce Section 5 (continuous, 10 s).

    ``rate`` [Hz]: controller rate in sampled mode (None = the scenario's ``sample_rate``);
    ``continuous_step`` [s]: largest RK4 step of the continuous form **(choice)**;
    ``plant_step`` [s]: largest plant RK4 sub-step between samples **(choice)**; both are
    divided further where the plant's friction is stiffer (:func:`annsym.closed_loop.plant_step_for`);
    ``log_period`` [s];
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
            check_positive(name, getattr(self, name))
        if self.rate is not None:
            check_positive("rate", self.rate, "Hz")

    def plant_step_for(self, scenario: Scenario, friction_scale: float = 1.0) -> float:
        """The largest plant RK4 step [s] of ``scenario`` in this mode: ``plant_step`` (sampled)
        or ``continuous_step`` (continuous), bounded by the stiffness of its friction
        (:func:`annsym.closed_loop.plant_step_for`, ``friction_scale`` as there)."""
        largest = self.continuous_step if self.mode == "continuous" else self.plant_step
        return plant_step_for(scenario, largest, friction_scale)

    def timing(self, scenario: Scenario, friction_scale: float = 1.0) -> Timing:
        """The time discretisation of ``scenario``: steps per log row rounded so rows fall on
        steps; the continuous step is ``continuous_step`` divided into the fewest equal steps
        within the plant's stiffness bound (so the log grid stays that of ``continuous_step``;
        ``friction_scale`` as :func:`annsym.closed_loop.plant_step_for`)."""
        return self.timing_of(scenario.params.sample_rate, self.plant_step_for(scenario, friction_scale))

    def timing_of(self, sample_rate: float, step: float) -> Timing:
        """:meth:`timing` of a scenario whose ``sample_rate`` [Hz] and plant step ``step`` [s]
        (:meth:`plant_step_for`) are known."""
        if self.mode == "continuous":
            dt, n_sub = self.continuous_step / plant_substeps(self.continuous_step, step), 1
        else:
            dt = 1.0 / (self.rate if self.rate is not None else sample_rate)
            n_sub = plant_substeps(dt, step)
        steps_per_log = max(1, round(self.log_period / dt))
        return Timing(self.mode, dt, n_sub, steps_per_log)


@dataclass
class SimulationResult:
    """Logged signals (``rows``: one row per log time t = 0, Δ, …, T, ``columns`` names: see
    :func:`annsym.closed_loop.log_columns`; SI units) and run facts: ``wall_time_s`` [s],
    ``compile_cached`` (the compiled rollout came from the cache), ``diverged`` (None, or where
    it stopped), ``final_state`` (the closed-loop state at the end of the last computed chunk,
    its time in ``final_state["t"]``; empty after a divergence)."""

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
        timing = config.timing(scenario)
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
    """The closed loop of ``scenario`` with ``timing`` (and its sensing model), from the
    registry's Functions."""
    return registry(scenario).closed_loop(timing, scenario.sensing)


#: the plants :func:`simulate` runs against: our symbolic eq. (4), or MuJoCo (sim.mujoco_plant)
PLANTS = ("symbolic", "mujoco")


def simulate(
    scenario: Scenario | None = None,
    config: SimulationConfig | None = None,
    *,
    quiet: bool = False,
    warn: bool = True,
    plant: str = "symbolic",
    start: dict[str, np.ndarray] | None = None,
    limits: Limits | None = None,
) -> SimulationResult:
    """Run the closed loop of ``scenario`` (:class:`annsym.scenario.Scenario`; None: the paper's
    Section 5) as ``config`` says (:class:`SimulationConfig`; None: continuous, 10 s).

    Returns a :class:`SimulationResult`: one row per log time t = 0, Δ, …, T (Δ =
    ``config.log_period`` [s], T = ``config.duration`` [s]), SI units (m, rad, N m). The rollout
    is compiled once per structure and cached (the first run of the paper's scenario takes 5–7 s, mostly gcc); ``quiet``
    silences the compile message and the progress bar (shown on a terminal only). A run that
    leaves the valid scenario (:func:`scenario_warnings`) issues a :class:`ScenarioWarning`
    (``warnings.warn``) per reason, unless ``warn`` is False. Raises
    :class:`SimulationDivergedError` (with the partial result) if any logged signal becomes
    non-finite, :class:`SimulationError` (a ``ValueError``) for a log that would not fit
    (:func:`check_log_size`). ``plant="mujoco"`` runs the sampled controller against MuJoCo
    instead (:func:`sim.mujoco_plant.simulate_mujoco`). ``start``: the ``final_state`` of an
    earlier run of a scenario of the same structure to continue from (time, plant, adaptive
    state, the memory of the limits and the sensors' state), e.g. with a runtime parameter
    such as ``tau_max`` changed; the rows' t continue from its time (symbolic plant). Before any
    work the run's memory and time are estimated and checked against ``limits``
    (:class:`annsym.budget.Limits`; None: the defaults and ``$ANNSYM_MAX_MEMORY_GB``,
    ``$ANNSYM_MAX_HOURS``), and a rate outside :func:`annsym.budget.check_rate`'s range is
    refused: :class:`SimulationError` naming the setting (:func:`check_work`)."""
    if plant not in PLANTS:
        raise SimulationError(f"plant: must be one of {PLANTS}, got {plant!r}")
    if scenario is not None and not isinstance(scenario, Scenario):
        raise SimulationError(
            f"scenario: must be an annsym.Scenario or None, got {type(scenario).__name__} {scenario!r:.40}; "
            "e.g. Scenario(robot=load_robot(...).description)"
        )
    if config is not None and not isinstance(config, SimulationConfig):
        raise SimulationError(f"config: must be a SimulationConfig or None, got {type(config).__name__} {config!r:.40}")
    scenario = scenario if scenario is not None else Scenario()
    config = config or SimulationConfig()
    check_limits(scenario, config)
    if scenario.sensing.active and (config.mode != "sampled" or plant != "symbolic"):
        raise SimulationError(
            "sensing: the sensing model needs mode 'sampled' and the symbolic plant (the controller reads samples)"
        )
    if start is not None and plant != "symbolic":
        raise SimulationError("start: continuing a run needs the symbolic plant")
    check_log_size(scenario, config)
    check_work(scenario, config, limits)
    if warn:
        for msg in scenario_warnings(scenario, config):
            warnings.warn(msg.removeprefix("annsym: warning: "), ScenarioWarning, stacklevel=2)
    if plant == "mujoco":
        from sim.mujoco_plant import simulate_mujoco

        return simulate_mujoco(scenario, config, quiet=quiet)
    params = scenario.params
    started = time.perf_counter()
    timing = config.timing(scenario)
    n_total = max(1, round(config.duration / timing.log_period)) + 1  # rows at 0, Δ, ..., T
    sensing = scenario.sensing
    # the chunk does not depend on the duration: one compiled unit serves every duration (a
    # short run computes one chunk and keeps its first rows)
    n_chunk = max(1, round(config.chunk / timing.log_period))
    spec = {
        "config": asdict(config) | {"duration": None},
        "timing": asdict(timing),
        "scenario": scenario.structure(),
        "n_chunk": n_chunk,
    }
    if sensing.active:
        spec["sensing"] = sensing.structure()
    loop_cache: list[ClosedLoop] = []

    def loop() -> ClosedLoop:
        if not loop_cache:
            loop_cache.append(build_loop(scenario, timing))
        return loop_cache[0]

    rollout, cached = compiled("closed_loop_rollout", spec, lambda: loop().rollout(n_chunk), quiet=quiet)
    desc = scenario.robot
    columns = log_columns(desc.n, desc.m, desc.p) + (sensing_columns(desc.n, desc.m) if sensing.active else [])
    layout = ClosedLoop.layout_only(desc, params.N_h, sensing)
    if start is None:
        X = pack_initial_state(scenario)
    else:
        X = layout.pack_state(start["t"], start["q"], start["qd"], start, start.get("sensors", ()))
    P = pack_params(scenario, timing.dt)
    # camera noise: one column per sample, the run's samples then zeros to fill the last chunk
    spl = timing.steps_per_log
    noise = noise_sequence(scenario, (n_total - 1) * spl + 1, pad_to=-(-n_total // n_chunk) * n_chunk * spl)
    chunks: list[np.ndarray] = []
    n_done = 0
    diverged = None
    with progress(config.duration, "simulating", "s", quiet=quiet) as bar:
        while n_done < n_total:
            if noise is None:
                X_end, rows = rollout(X, P)
            else:
                X_end, rows = rollout(X, P, noise[:, n_done * spl : (n_done + n_chunk) * spl])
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
            bar.update(min(rows.shape[0] * timing.log_period, config.duration - bar.n))
            n_done += rows.shape[0]
            X = np.array(X_end).ravel()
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


def run_size(scenario: Scenario, config: SimulationConfig) -> budget.RunSize:
    """What sizes the run of ``scenario`` with ``config`` (:class:`annsym.budget.RunSize`),
    from the settings alone: nothing is built."""
    desc = scenario.robot
    timing = config.timing(scenario)
    columns = len(log_columns(desc.n, desc.m, desc.p))
    columns += len(sensing_columns(desc.n, desc.m)) if scenario.sensing.active else 0
    return budget.RunSize(
        n=desc.n,
        m=desc.m,
        p=desc.p,
        n_hidden=scenario.params.N_h,
        duration=config.duration,
        dt=timing.dt,
        n_sub=timing.n_sub,
        steps_per_log=timing.steps_per_log,
        columns=columns,
        chunk_rows=max(1, round(config.chunk / timing.log_period)),
        sampled=config.mode == "sampled",
        rate_setting="rate" if config.rate is not None else "sample_rate",
    )


def check_rate(scenario: Scenario, config: SimulationConfig) -> None:
    """Refuse a sampled rate outside the range of :func:`annsym.budget.check_rate` (far below
    the sampled-stability limit of SPEC §8, or above a sane bound)."""
    if config.mode != "sampled":
        return
    rate, setting = (config.rate, "rate") if config.rate is not None else (scenario.sample_rate, "sample_rate")
    budget.check_rate(rate, scenario.stability_rate(), config.plant_step_for(scenario), setting, scenario.robot.name)
    budget.check_trajectory_rate(rate, scenario.trajectory, setting)


def check_work(scenario: Scenario, config: SimulationConfig, limits: Limits | None = None) -> None:
    """Before any work: refuse (:class:`SimulationError`, one line naming the setting) a rate out
    of range (:func:`check_rate`) and a run whose estimated memory or time
    (:func:`annsym.budget.run`) exceeds ``limits`` (None: :meth:`annsym.budget.Limits.from_env`)."""
    limits = limits or Limits.from_env()
    desc = scenario.robot
    try:  # the build first (N_h, the chain), then the rate, then the whole run
        budget.check(budget.build(desc.n, desc.m, desc.p, scenario.params.N_h), limits, "building this model")
        check_rate(scenario, config)
        budget.check(budget.run(run_size(scenario, config)), limits, "this run")
    except budget.BudgetError as exc:
        raise SimulationError(str(exc)) from None


def check_limits(scenario: Scenario, config: SimulationConfig) -> None:
    """Refuse a rate limit ``dtau_max`` in the continuous form (SPEC §9): it limits the change
    of τ per sample relative to the torque applied over the previous one, and the continuous
    form has no samples (its τ is limited in magnitude only)."""
    if config.mode == "continuous" and np.any(np.isfinite(scenario.runtime_vectors()["dtau_max"])):
        raise SimulationError(
            "dtau_max: a torque rate limit needs the sampled form (--mode sampled); the continuous "
            "form has no previous sample to limit the change against"
        )


def pack_initial_state(scenario: Scenario) -> np.ndarray:
    """X(0): q(0) = ``scenario.q0``, q̇(0) = 0 (Section 5: q(0) = 0), the adaptive estimates
    and the sensing state (:func:`annsym.sensing.initial_state`)."""
    sensing = scenario.sensing
    layout = ClosedLoop.layout_only(scenario.robot, scenario.n_hidden, sensing)
    x0 = scenario.initial_state()
    sensors = sensing_initial_state(sensing, scenario.robot, x0["q"]) if sensing.active else ()
    return layout.pack_state(0.0, x0["q"], x0["qd"], {k: x0[k] for k in layout.state_shapes}, sensors)


def pack_params(scenario: Scenario, Ts: float | None = None) -> np.ndarray:
    """P: the runtime parameter vectors, the disturbance gain and, with sensing, its values at
    the sample period ``Ts`` [s] (:meth:`annsym.sensing.SensingModel.runtime_vector`)."""
    sensing = scenario.sensing
    layout = ClosedLoop.layout_only(scenario.robot, scenario.n_hidden, sensing)
    values = ()
    if sensing.active:
        if Ts is None:
            raise ValueError("Ts: the sensing model's values need the sample period")
        values = sensing.runtime_vector(scenario.robot, Ts)
    return layout.pack_params(scenario.runtime_vectors(), scenario.disturbance_gain, values)


def noise_sequence(scenario: Scenario, n_samples: int, pad_to: int | None = None) -> np.ndarray | None:
    """The camera noise of the scenario's sensing model as the rollout takes it, (m, samples)
    [m]: :meth:`annsym.sensing.SensingModel.noise_samples` of ``n_samples`` samples, zero
    columns up to ``pad_to``; None when the model has no noise."""
    sensing = scenario.sensing
    if not sensing.noise:
        return None
    m = scenario.robot.m
    out = np.zeros((m, max(n_samples, pad_to or 0)))
    out[:, :n_samples] = sensing.noise_samples(n_samples, m).T
    return out


#: Largest in-memory log of one run [MB] (rows × columns × 8 bytes), unless ``ANNSYM_MAX_LOG_MB``
#: says otherwise: the log, its CSV and the C backend's output must fit in memory.
MAX_LOG_MB = 512


def max_log_bytes() -> int:
    """The log budget in bytes: ``$ANNSYM_MAX_LOG_MB`` (a number > 0) or :data:`MAX_LOG_MB`."""
    raw = os.environ.get("ANNSYM_MAX_LOG_MB")
    if raw is None:
        return MAX_LOG_MB * 2**20
    try:
        mb = float(raw)
    except ValueError:
        mb = math.nan
    if not (math.isfinite(mb) and mb > 0):
        raise SimulationError(f"ANNSYM_MAX_LOG_MB: must be a number > 0 (megabytes), got {raw!r}")
    return int(mb * 2**20)


def check_log_size(scenario: Scenario, config: SimulationConfig) -> None:
    """Refuse (:class:`SimulationError`, one line) a run whose log would not fit in
    :func:`max_log_bytes`, saying how long a run may be."""
    desc = scenario.robot
    n_cols = len(log_columns(desc.n, desc.m, desc.p))
    n_cols += len(sensing_columns(desc.n, desc.m)) if scenario.sensing.active else 0
    log_period = config.timing(scenario).log_period
    rows = config.duration / log_period + 1
    budget = max_log_bytes()
    if rows * n_cols * 8 > budget:
        longest = (budget / (n_cols * 8) - 1) * log_period
        raise SimulationError(
            f"duration: {config.duration:g} s would log {rows:.3g} rows of {n_cols} values "
            f"({rows * n_cols * 8 / 2**30:.3g} GiB); at most {longest:.0f} s fit in the log limit of "
            f"{budget / 2**20:.0f} MB (set ANNSYM_MAX_LOG_MB to change it; codegen.soak runs for hours)"
        )


#: Samples of the joint ranges from which the reach is estimated, and gradient-ascent refinements.
REACH_SAMPLES, REACH_REFINE, REACH_ITERATIONS = 256, 8, 60

#: Reference samples per second checked against the reach (at most :data:`WORKSPACE_MAX_SAMPLES`).
WORKSPACE_SAMPLES_PER_S, WORKSPACE_MAX_SAMPLES = 100, 100_000


@cache
def workspace_reach(scenario: Scenario) -> float:
    """The reach of the scenario's arm [m]: max ‖x(q)‖ within its joint ranges (x: the tip on the
    task axes, relative to the base origin, at the true φ). Estimated from
    :data:`REACH_SAMPLES` seeded samples (as :func:`annsym.defaults.reach`), the best
    :data:`REACH_REFINE` refined by projected gradient ascent of ‖x(q)‖² within the ranges: an
    estimate from below, within a fraction of a millimetre of the PUMA's analytic reach."""
    import casadi as ca

    robot = scenario.model
    desc = scenario.robot
    q = ca.SX.sym("q", robot.n)
    x = robot.fk(q, np.array(desc.phi_true))
    r2 = ca.sumsqr(x)
    f = ca.Function("reach2", [q], [r2, ca.gradient(r2, q)])
    ranges = np.array(desc.joint_ranges or ((-np.pi, np.pi),) * robot.n, dtype=float)
    lo, hi = ranges[:, 0], ranges[:, 1]
    samples = robot.sample_joints(np.random.default_rng(0), REACH_SAMPLES)
    fm = f.map(len(samples))
    values = np.array(fm(samples.T)[0]).ravel()
    best = float(values.max())
    for q_i in samples[np.argsort(values)[-REACH_REFINE:]]:
        step = 0.5
        v, g = (np.array(a).ravel() for a in f(q_i))
        for _ in range(REACH_ITERATIONS):
            cand = np.clip(q_i + step * g / max(np.linalg.norm(g), 1e-12), lo, hi)
            v_c, g_c = (np.array(a).ravel() for a in f(cand))
            if v_c[0] > v[0]:
                q_i, v, g = cand, v_c, g_c
            else:
                step *= 0.5
                if step < 1e-6:
                    break
        best = max(best, float(v[0]))
    return math.sqrt(best)


def workspace_exit(scenario: Scenario, duration: float) -> tuple[float, float, float] | None:
    """Where the reference leaves the reachable workspace within ``duration`` [s]: (t [s],
    ‖x_d(t)‖ [m], reach [m]) at the first sampled time with ‖x_d(t)‖ > :func:`workspace_reach`
    (x_d relative to the base origin, on the task axes), or None if it stays inside. The
    criterion is necessary, not sufficient: a reference inside the reach may still cross a
    hole of the workspace, but one outside it cannot be reached by the arm within its joint
    ranges. (The simulated plant has no joint stops: it may follow a little further, out to the
    arm's full stretch, before the error grows.)"""
    n = int(min(WORKSPACE_MAX_SAMPLES, max(2, math.ceil(duration * WORKSPACE_SAMPLES_PER_S) + 1)))
    t = np.linspace(0.0, duration, n)
    xd = np.array(scenario.trajectory_function().map(n)(t.reshape(1, -1))[0])
    dist = np.linalg.norm(xd, axis=0)
    reach = workspace_reach(scenario)
    if dist.max() <= reach:
        return None
    k = int(np.argmax(dist > reach))
    return float(t[k]), float(dist[k]), reach


class ScenarioWarning(UserWarning):
    """The run leaves the scenario the controller is valid for: the reference leaves the
    reachable workspace, or the sampled rate is below the sampled-stability limit."""


def workspace_warning(scenario: Scenario, config: SimulationConfig) -> str | None:
    """The warning when the reference leaves the reachable workspace during the run
    (:func:`workspace_exit`), or None."""
    found = workspace_exit(scenario, config.duration)
    if found is None:
        return None
    t, dist, reach = found
    return (
        f"annsym: warning: the reference leaves the reachable workspace at t = {t:.2f} s "
        f"(|x_d - base| = {dist:.4f} m > reach {reach:.4f} m of {scenario.robot.name} within its joint "
        "ranges); from there the run does not describe the real arm"
    )


def rate_warning(scenario: Scenario, config: SimulationConfig) -> str | None:
    """The warning when the sampled controller's rate is below the sampled-stability limit of
    the held torque (SPEC §8, :meth:`annsym.scenario.Scenario.stability_rate`), or None."""
    if config.mode != "sampled":
        return None
    rate = config.rate if config.rate is not None else scenario.sample_rate
    limit = scenario.stability_rate()
    if rate >= limit:
        return None
    return (
        f"annsym: warning: the controller rate {rate:g} Hz is below the sampled-stability limit {limit:.0f} Hz of "
        f"{scenario.robot.name} with these gains (T_s < 2 M_ii / (K2_i + 2 k_u delta_M^2 / epsilon)); "
        "expect torque chatter"
    )


def scenario_warnings(scenario: Scenario, config: SimulationConfig) -> list[str]:
    """Every way the run leaves the valid scenario, one line each (rate first, then workspace)."""
    return [msg for msg in (rate_warning(scenario, config), workspace_warning(scenario, config)) if msg]
