"""Bounds on the work a run's settings ask for, estimated and checked before any work.

Every setting that sizes work — the controller rate and the duration (integration steps and log
rows), N_h (the closed-loop state and the compiled rollout), the chain length (the symbolic
dynamics), the rows of a CSV trajectory (its spline), the samples of a study — is turned into an
estimate of memory [bytes] and time [s] here, from sizes alone (nothing is built), and compared
with :class:`Limits`. A refusal is a :class:`BudgetError` (a ``ValueError``) of one line naming
the setting, the estimate, the limit and how to raise it. Rates outside
[:func:`min_rate`, :data:`MAX_RATE_HZ`] are refused outright: below, the held torque is far past
the sampled-stability limit (SPEC §8) and the plant sub-steps per sample explode; above, a sample
is shorter than any controller step could take; so is a rate below twice the reference's highest
frequency (:func:`check_trajectory_rate`). Input files are read through :func:`read_limited`.

The estimates are rough (calibrated on the 2-CPU machine of the README, within a factor of about
two) and err on the large side; their job is to tell a typo (``sample_rate = 1e9``, ``N_h =
1000000``) from a run, not to predict to the second.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from pathlib import Path

#: Default memory limit of one command's estimate [GB]; ``--max-memory-gb`` or ``$ANNSYM_MAX_MEMORY_GB``.
DEFAULT_MAX_MEMORY_GB = 4.0
#: Default time limit of one command's estimate [h]; ``--max-hours`` or ``$ANNSYM_MAX_HOURS``.
DEFAULT_MAX_HOURS = 2.0
#: Default largest CSV trajectory [rows]; ``$ANNSYM_MAX_TRAJECTORY_ROWS``. The spline fit of the
#: stamps grows with the square of their count (10^4 rows: 0.2 s, 10^5: 10 s, 3·10^5: 110 s).
DEFAULT_MAX_TRAJECTORY_ROWS = 100_000
#: Highest controller rate [Hz]: a sample of 1 µs is shorter than the controller step itself.
MAX_RATE_HZ = 1e6
#: Lowest controller rate as a fraction of the sampled-stability limit (SPEC §8): between it
#: and the limit a run is warned about (``ScenarioWarning``), below it refused.
MIN_RATE_FRACTION = 0.01
#: Most plant RK4 sub-steps per controller sample (they are unrolled in the compiled sample):
#: with the default plant step of 0.1 ms, rates below 10 Hz; with a stiffer plant's step
#: (:func:`annsym.closed_loop.plant_step_for`, e.g. the Z1's 6.0 µs) higher rates.
MAX_PLANT_SUBSTEPS = 1000
#: Largest input file [bytes] by kind: TOML (parameters, robot data, uncertainty sets), URDF, CSV.
MAX_INPUT_BYTES = {"toml": 4 << 20, "urdf": 64 << 20, "csv": 256 << 20}

# --- calibration of the estimates (measured; see the module docstring) ----------------------
#: Python, CasADi and numpy loaded [bytes].
BASE_BYTES = 0.25e9
#: Memory per closed-loop state entry while the rollout is built and compiled (the graph in
#: Python and gcc's on the generated C) [bytes]: 165 kB measured for planar2, N_h = 60…240.
BUILD_BYTES_PER_STATE = 170e3
#: gcc on the rollout [s] at REFERENCE_STATES entries, growing with the power COMPILE_EXPONENT.
COMPILE_SECONDS, REFERENCE_STATES, COMPILE_EXPONENT = 5.0, 800, 1.6
#: One compiled controller sample [s] per state entry, and one plant sub-step of a 3-joint arm.
SAMPLE_SECONDS_PER_STATE, SUBSTEP_SECONDS = 5e-9, 1.2e-6
#: One continuous RK4 step (four evaluations of the whole right-hand side) [s] per state entry.
CONTINUOUS_SECONDS_PER_STATE = 2.5e-8
#: The study engine's sample against the in-process rollout's (README: 0.14 against 0.35 s).
ENGINE_FACTOR = 0.4
#: The symbolic dynamics and checks of a chain of CHAIN_REFERENCE joints (annsym verify, 1000
#: samples): memory [bytes] and time [s], growing with the powers of the joint count below
#: (peak memory above the start-up and time at 10, 15, 20 joints: 0.05, 0.33, 1.1 GB; 11, 27, 94 s;
#: at 30 joints 6 GB and 320 s, as issue 17 reported).
CHAIN_REFERENCE, CHAIN_BYTES, CHAIN_MEMORY_EXPONENT = 20, 1.1e9, 4.2
CHAIN_SECONDS, CHAIN_TIME_EXPONENT = 94.0, 3.5
#: A study's sample held in memory (its draw, engine record and scenario) [bytes], and its preparation [s].
SAMPLE_BYTES, SAMPLE_PREPARE_SECONDS = 20e3, 8e-3
#: Bytes held per logged value: the rows, their copy when stacked, the CSV being written.
LOG_COPIES = 3


class BudgetError(ValueError):
    """A setting asks for more work than a limit allows, or for a rate outside its range."""


def _env_number(name: str, default: float) -> float:
    """``$name`` as a number > 0, or ``default`` when unset."""
    raw = os.environ.get(name)
    if raw is None or raw == "":
        return default
    try:
        value = float(raw)
    except ValueError:
        value = math.nan
    if not (math.isfinite(value) and value > 0):
        raise BudgetError(f"{name}: must be a number > 0, got {raw!r}")
    return value


@dataclass(frozen=True)
class Limits:
    """The limits the estimates are checked against: ``max_memory_gb`` [GB], ``max_hours`` [h],
    ``max_trajectory_rows`` (rows of a CSV trajectory)."""

    max_memory_gb: float = DEFAULT_MAX_MEMORY_GB
    max_hours: float = DEFAULT_MAX_HOURS
    max_trajectory_rows: int = DEFAULT_MAX_TRAJECTORY_ROWS

    def __post_init__(self) -> None:
        for name in ("max_memory_gb", "max_hours", "max_trajectory_rows"):
            value = getattr(self, name)
            number = isinstance(value, int | float) and not isinstance(value, bool)
            if not (number and math.isfinite(value) and value > 0):
                raise BudgetError(f"{name}: must be a number > 0, got {value!r}")

    @classmethod
    def from_env(cls, max_memory_gb: float | None = None, max_hours: float | None = None) -> Limits:
        """The limits of ``$ANNSYM_MAX_MEMORY_GB``, ``$ANNSYM_MAX_HOURS`` and
        ``$ANNSYM_MAX_TRAJECTORY_ROWS`` (the defaults where unset), with the given ones (command
        line options) on top."""
        return cls(
            max_memory_gb=max_memory_gb or _env_number("ANNSYM_MAX_MEMORY_GB", DEFAULT_MAX_MEMORY_GB),
            max_hours=max_hours or _env_number("ANNSYM_MAX_HOURS", DEFAULT_MAX_HOURS),
            max_trajectory_rows=int(_env_number("ANNSYM_MAX_TRAJECTORY_ROWS", DEFAULT_MAX_TRAJECTORY_ROWS)),
        )


@dataclass(frozen=True)
class Estimate:
    """Memory [bytes] and time [s] of a piece of work, each with the setting that drives it."""

    memory: float
    seconds: float
    memory_setting: str
    time_setting: str

    def __add__(self, other: Estimate) -> Estimate:
        memory_setting = self.memory_setting if self.memory >= other.memory else other.memory_setting
        time_setting = self.time_setting if self.seconds >= other.seconds else other.time_setting
        return Estimate(self.memory + other.memory, self.seconds + other.seconds, memory_setting, time_setting)


def _hours(seconds: float) -> str:
    if seconds < 3600:
        return f"{seconds / 60:.3g} min"
    if seconds < 3.6e7:
        return f"{seconds / 3600:.3g} h"
    return f"{seconds / 3.15e7:.3g} years"


def check(estimate: Estimate, limits: Limits, what: str) -> None:
    """Refuse ``estimate`` of ``what`` (e.g. "this run") past ``limits``: one line naming the
    setting that drives it, the estimate, the limit and how to raise it."""
    gb = estimate.memory / 1e9
    if gb > limits.max_memory_gb:
        raise BudgetError(
            f"{estimate.memory_setting}: {what} would need about {gb:.3g} GB of memory (estimate), above the "
            f"limit of {limits.max_memory_gb:g} GB (raise it with --max-memory-gb or ANNSYM_MAX_MEMORY_GB)"
        )
    if estimate.seconds > limits.max_hours * 3600:
        raise BudgetError(
            f"{estimate.time_setting}: {what} would take about {_hours(estimate.seconds)} (estimate), above the "
            f"limit of {limits.max_hours:g} h (raise it with --max-hours or ANNSYM_MAX_HOURS)"
        )


# --- sizes ------------------------------------------------------------------------------------
def state_size(n: int, m: int, p: int, n_hidden: int) -> int:
    """Entries of the closed-loop state (annsym.closed_loop.ClosedLoop.nx) without building it:
    t, q, q̇, φ̂_J, Ŵ1 (n × (N_h+1)), V̂1 (N_h × N_z), the limits' memory (2n); N_z = 4m + n + 1."""
    return 1 + 2 * n + p + n * (n_hidden + 1) + n_hidden * (4 * m + n + 1) + 2 * n


def build(n: int, m: int, p: int, n_hidden: int) -> Estimate:
    """Building and compiling one closed-loop rollout of these sizes (and the chain's dynamics)."""
    nx = state_size(n, m, p, n_hidden)
    seconds = COMPILE_SECONDS * (nx / REFERENCE_STATES) ** COMPILE_EXPONENT
    return Estimate(BUILD_BYTES_PER_STATE * nx, seconds, "N_h", "N_h") + chain(n)


def chain(n: int) -> Estimate:
    """The symbolic dynamics of an ``n``-joint chain and annsym verify's checks of them."""
    scale = n / CHAIN_REFERENCE
    memory = CHAIN_BYTES * scale**CHAIN_MEMORY_EXPONENT
    return Estimate(memory, CHAIN_SECONDS * scale**CHAIN_TIME_EXPONENT, "joints", "joints")


# --- rates ------------------------------------------------------------------------------------
def min_rate(stability_rate: float, plant_step: float) -> float:
    """The lowest controller rate [Hz] accepted: :data:`MIN_RATE_FRACTION` of the
    sampled-stability limit, and at most :data:`MAX_PLANT_SUBSTEPS` plant steps per sample of
    ``plant_step`` [s], the scenario's (:func:`annsym.closed_loop.plant_step_for`: bounded by
    its friction's stiffness)."""
    return max(MIN_RATE_FRACTION * stability_rate, 1.0 / (MAX_PLANT_SUBSTEPS * plant_step))


def check_rate(rate: float, stability_rate: float, plant_step: float, setting: str, robot: str) -> None:
    """Refuse a controller rate [Hz] outside [:func:`min_rate`, :data:`MAX_RATE_HZ`]."""
    if rate > MAX_RATE_HZ:
        raise BudgetError(
            f"{setting}: {rate:g} Hz is above the highest controller rate, {MAX_RATE_HZ:g} Hz (a sample of "
            f"{1e6 / rate:.3g} µs is shorter than the controller step takes)"
        )
    low = min_rate(stability_rate, plant_step)
    if rate < low:
        raise BudgetError(
            f"{setting}: {rate:g} Hz is below the lowest controller rate {low:.3g} Hz of {robot} with these gains "
            f"(a hundredth of the sampled-stability limit {stability_rate:.0f} Hz, SPEC §8, and at most "
            f"{MAX_PLANT_SUBSTEPS} plant steps per sample)"
        )


def trajectory_frequency(trajectory: object) -> float | None:
    """The highest frequency [Hz] of a periodic reference (a circle's or a back-and-forth line's
    1/period, a sum of sines' largest frequency), or None (a line, a sampled CSV)."""
    frequencies = getattr(trajectory, "frequencies", None)
    if frequencies:
        return max(f for axis in frequencies for f in axis)
    period = getattr(trajectory, "period", None)
    return 1.0 / period if isinstance(period, int | float) and period > 0 else None


def check_trajectory_rate(rate: float, trajectory: object, setting: str) -> None:
    """Refuse a controller rate [Hz] below twice the reference's highest frequency (Nyquist):
    the sampled controller could not even see the reference it is to follow."""
    f = trajectory_frequency(trajectory)
    if f is not None and rate < 2 * f:
        raise BudgetError(
            f"{setting}: {rate:g} Hz is below twice the highest frequency {f:.3g} Hz of the reference "
            f"{getattr(trajectory, 'name', '')} (Nyquist): the sampled controller cannot follow it"
        )


# --- runs -------------------------------------------------------------------------------------
@dataclass(frozen=True)
class RunSize:
    """What sizes one closed-loop run: the robot's n, m, p, N_h, the duration [s], the step
    ``dt`` [s] (controller sample or RK4 step), plant sub-steps per step, steps per log row, log
    columns, log rows per compiled chunk, and whether it is the sampled form."""

    n: int
    m: int
    p: int
    n_hidden: int
    duration: float
    dt: float
    n_sub: int
    steps_per_log: int
    columns: int
    chunk_rows: int
    sampled: bool
    rate_setting: str = "rate"

    @property
    def states(self) -> int:
        return state_size(self.n, self.m, self.p, self.n_hidden)

    def step_seconds(self) -> float:
        """One controller sample (sampled) or RK4 step (continuous) of the compiled rollout [s]."""
        if not self.sampled:
            return CONTINUOUS_SECONDS_PER_STATE * self.states
        return SAMPLE_SECONDS_PER_STATE * self.states + SUBSTEP_SECONDS * self.n_sub * (self.n / 3) ** 2

    def steps(self) -> float:
        """Steps of the whole run (at least one log interval)."""
        return max(self.duration, self.dt * self.steps_per_log) / self.dt


def run(size: RunSize) -> Estimate:
    """One closed-loop run: the build, the rollout's work arrays (a state per step of a log
    interval and per row of a chunk), the log and the steps."""
    log_rows = size.duration / (size.dt * size.steps_per_log) + 1
    log = Estimate(LOG_COPIES * 8 * log_rows * size.columns, 0.0, "duration", "duration")
    work = 8.0 * size.states * (size.steps_per_log + size.chunk_rows + size.n_sub)
    steps = Estimate(work, size.steps() * size.step_seconds(), size.rate_setting, "duration")
    base = Estimate(BASE_BYTES, 0.0, "N_h", "N_h")
    return base + build(size.n, size.m, size.p, size.n_hidden) + log + steps


def study(size: RunSize, count: int, rollout_seconds: float, workers: int) -> Estimate:
    """A study of ``count`` samples: the engine's build, the samples held and prepared, and their
    runs, which the in-process rollout would take ``rollout_seconds`` for (the sum over the
    samples of their steps × :meth:`RunSize.step_seconds`), shared by ``workers`` engines."""
    base = Estimate(BASE_BYTES, 0.0, "N_h", "N_h")
    seconds = count * SAMPLE_PREPARE_SECONDS + ENGINE_FACTOR * rollout_seconds / max(1, workers)
    work = Estimate(count * SAMPLE_BYTES, seconds, "samples", "samples")
    return base + build(size.n, size.m, size.p, size.n_hidden) + work


# --- files ------------------------------------------------------------------------------------
def read_limited(path: str | Path, kind: str, what: str = "") -> bytes:
    """The bytes of the input file ``path`` of ``kind`` (a key of :data:`MAX_INPUT_BYTES`), read
    with its size limit: a larger file, or a device or pipe that does not end within it
    (``/dev/zero``), is a :class:`BudgetError` naming the file and the limit; ``OSError`` as
    ``open`` raises it. ``what`` prefixes the message (e.g. "trajectory")."""
    limit = MAX_INPUT_BYTES[kind]
    prefix = f"{what}: " if what else ""
    with open(path, "rb") as fh:
        try:
            size = os.fstat(fh.fileno()).st_size
        except OSError:
            size = 0
        if size > limit:
            raise BudgetError(
                f"{prefix}{path}: {size / 2**20:.3g} MB is above the limit of {limit >> 20} MB for a {kind} file"
            )
        data = fh.read(limit + 1)
    if len(data) > limit:
        raise BudgetError(f"{prefix}{path}: does not end within the limit of {limit >> 20} MB for a {kind} file")
    return data


def check_trajectory_rows(rows: int, path: str | Path, limits: Limits | None = None) -> None:
    """Refuse a CSV trajectory of more than ``max_trajectory_rows`` rows, before it is parsed."""
    limits = limits or Limits.from_env()
    if rows > limits.max_trajectory_rows:
        fit = 1e-9 * rows**2
        raise BudgetError(
            f"trajectory: {path} has {rows} rows, above the limit of {limits.max_trajectory_rows} (its spline fit "
            f"would take about {_hours(fit)}; resample the file, or raise the limit with ANNSYM_MAX_TRAJECTORY_ROWS)"
        )


__all__ = [
    "BudgetError",
    "Estimate",
    "Limits",
    "RunSize",
    "build",
    "chain",
    "check",
    "check_rate",
    "check_trajectory_rate",
    "check_trajectory_rows",
    "min_rate",
    "read_limited",
    "run",
    "state_size",
    "study",
    "trajectory_frequency",
]
