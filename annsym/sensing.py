"""Realistic sensing of the sampled closed loop: what the controller measures instead of the truth.

Four effects, each off by default (then the controller reads the exact q, q̇ and x, as in the
paper), each applied at every controller sample t_k = k T_s:

- **encoder quantization**: the measured joint position is the true q on the encoder grid,
  q_m = floor(q / r + o) · r, with r one count (2π / counts per revolution [rad], or
  1 / counts per metre [m] for a prismatic joint) and o = 0 (``"floor"``: a counter, which
  drops the fraction of a count) or o = ½ (``"nearest"``);
- **velocity from differentiated encoder positions**: the backward difference of q_m over T_s
  through a first-order low-pass of cutoff f_c, discretised exactly for an input held over each
  sample (the difference is the mean velocity over [t_(k−1), t_k]):
  v_k = α v_(k−1) + β (q_m,k − q_m,(k−1)),  α = exp(−2π f_c T_s),  β = (1 − α) / T_s;
  f_c = ∞ is the bare difference. Its state (q_m,(k−1), v_(k−1)) lives in the loop, not in the
  controller; it starts at (q_m(0), 0): the arm is at rest at t = 0;
- **camera noise**: x_m = x + n_k, n_k zero-mean Gaussian of σ_x [m] per axis, drawn once per
  run by numpy (``default_rng(seed)``, :meth:`SensingModel.noise_samples`) and handed to every
  backend as the same input sequence;
- **one-sample computation delay**: τ computed from the sample at t_k is applied from t_(k+1);
  the plant holds the previous sample's τ meanwhile (0 during the first sample).

The controller's equations are untouched: it just sees q_m, q̇_m (the filtered velocity) and x_m.
:func:`sensing_columns` names the measured signals the log adds when sensing is on.
"""

from __future__ import annotations

import math
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import casadi as ca
import numpy as np

#: rounding of the encoder reading -> the offset o of floor(q / r + o)
ROUNDINGS = {"floor": 0.0, "nearest": 0.5}

#: presets of ``--sensing``
PRESETS = ("none", "realistic")

#: the realistic preset's velocity filter cutoff f_c [Hz] (**choice**, a few hundred Hz)
REALISTIC_CUTOFF = 200.0
#: the realistic preset's camera noise σ_x [m] per axis (0.1 mm, a good optical tracker)
REALISTIC_NOISE_X = 1e-4
#: the realistic preset's generic encoder: counts per motor revolution behind the joint's gear
MOTOR_ENCODER_COUNTS = 4096
#: a revolute joint without a gear in the robot data (G = 1, e.g. a URDF): a 20-bit joint encoder
DIRECT_ENCODER_COUNTS = 2**20
#: a prismatic joint: a 1 µm linear scale [counts per metre]
LINEAR_SCALE_COUNTS = 1e6

#: Published encoder resolution [counts per motor revolution] of the robots that have one. The
#: PUMA 560's incremental motor encoders as Unimate's controller counts them: 173.92, 239.59 and
#: 149.18 counts per degree of joints 1-3, i.e. 1000, 800 and 1000 counts per motor revolution
#: times the gear ratios |G| = 62.6111, 107.815, 53.7063 of the robot data (Corke's figures:
#: 9965, 13727, 8548 counts per radian).
PUBLISHED_MOTOR_COUNTS = {"puma560": (1000.0, 800.0, 1000.0)}

#: the keys of a [sensing] table (and of :meth:`SensingModel.from_mapping`)
TABLE_KEYS = ("preset", "encoder_counts", "encoder_rounding", "velocity_cutoff", "noise_x", "noise_seed", "delay")


class SensingError(ValueError):
    """An invalid sensing setting; the message names the key and the rule."""


@dataclass(frozen=True)
class SensingModel:
    """What the sensors of the simulated arm report (module docstring). Units: SI.

    ``encoder_counts``: counts per revolution (revolute joint) or per metre (prismatic), one per
    joint (None: exact q); ``encoder_rounding``: ``"floor"`` or ``"nearest"``;
    ``velocity_cutoff`` [Hz]: f_c of the differentiated-encoder velocity (None: exact q̇;
    ``math.inf``: the bare backward difference); ``noise_x`` [m]: σ_x of the camera noise (0:
    none) and ``noise_seed`` its seed (≥ 0); ``delay``: the one-sample computation delay.
    """

    encoder_counts: tuple[float, ...] | None = None
    encoder_rounding: str = "floor"
    velocity_cutoff: float | None = None
    noise_x: float = 0.0
    noise_seed: int = 0
    delay: bool = False

    def __post_init__(self) -> None:
        counts = self.encoder_counts
        if counts is not None:
            values = np.ravel(np.asarray(counts, dtype=object))
            if len(values) == 0 or not all(_number(v) and math.isfinite(v) and v > 0 for v in values):
                raise SensingError(f"encoder_counts: must be finite numbers > 0 (one per joint), got {counts!r}")
            object.__setattr__(self, "encoder_counts", tuple(float(v) for v in values))
        if self.encoder_rounding not in ROUNDINGS:
            raise SensingError(f"encoder_rounding: must be one of {sorted(ROUNDINGS)}, got {self.encoder_rounding!r}")
        fc = self.velocity_cutoff
        if fc is not None:
            if not (_number(fc) and fc > 0 and not math.isnan(fc)):
                raise SensingError(f"velocity_cutoff: must be a number > 0 Hz (inf: no low-pass), got {fc!r}")
            object.__setattr__(self, "velocity_cutoff", float(fc))
        if not (_number(self.noise_x) and math.isfinite(self.noise_x) and self.noise_x >= 0):
            raise SensingError(f"noise_x: must be a finite number >= 0 m, got {self.noise_x!r}")
        object.__setattr__(self, "noise_x", float(self.noise_x))
        seed = self.noise_seed
        if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
            raise SensingError(f"noise_seed: must be an integer >= 0, got {seed!r}")
        if not isinstance(self.delay, bool):
            raise SensingError(f"delay: must be true or false, got {self.delay!r}")

    # --- which effects --------------------------------------------------------------------
    @property
    def quantize(self) -> bool:
        return self.encoder_counts is not None

    @property
    def filter(self) -> bool:
        return self.velocity_cutoff is not None

    @property
    def noise(self) -> bool:
        return self.noise_x > 0

    @property
    def active(self) -> bool:
        """Any effect on (else the loop is the paper's, bit for bit)."""
        return self.quantize or self.filter or self.noise or self.delay

    def structure(self) -> dict[str, bool]:
        """The effects that are on: what fixes the compiled closed loop (the values are runtime)."""
        return {"quantize": self.quantize, "filter": self.filter, "noise": self.noise, "delay": self.delay}

    def describe(self) -> str:
        """One line naming the effects and their values."""
        if not self.active:
            return "ideal sensors"
        parts = []
        if self.quantize:
            counts = ", ".join(f"{c:g}" for c in self.encoder_counts or ())
            parts.append(f"encoders of ({counts}) counts, {self.encoder_rounding}")
        if self.filter:
            parts.append(f"velocity by difference and {self.velocity_cutoff:g} Hz low-pass")
        if self.noise:
            parts.append(f"x noise {1e3 * self.noise_x:g} mm (seed {self.noise_seed})")
        if self.delay:
            parts.append("one-sample delay")
        return "; ".join(parts)

    # --- values ---------------------------------------------------------------------------
    def for_robot(self, desc: Any) -> SensingModel:
        """This model checked against ``desc``: one encoder count per joint (a single value is
        broadcast). Raises :class:`SensingError` naming the field."""
        counts = self.encoder_counts
        if counts is None:
            return self
        if len(counts) == 1 and desc.n > 1:
            return replace(self, encoder_counts=counts * desc.n)
        if len(counts) != desc.n:
            raise SensingError(f"encoder_counts: needs 1 or {desc.n} values for {desc.name}, got {len(counts)}")
        return self

    def resolution(self, desc: Any) -> np.ndarray:
        """One encoder count per joint (n,): 2π / counts [rad], or 1 / counts [m] if prismatic."""
        counts = np.array(self.for_robot(desc).encoder_counts, dtype=float)
        span = np.where(prismatic_joints(desc), 1.0, 2.0 * math.pi)
        return span / counts

    def filter_coefficients(self, Ts: float) -> tuple[float, float]:
        """(α, β) of v_k = α v_(k−1) + β (q_m,k − q_m,(k−1)) at the sample period ``Ts`` [s]."""
        alpha = math.exp(-2.0 * math.pi * float(self.velocity_cutoff) * Ts)  # type: ignore[arg-type]
        return alpha, (1.0 - alpha) / Ts

    def runtime_vector(self, desc: Any, Ts: float) -> np.ndarray:
        """The values the compiled loop takes at run time, in the order of :meth:`unpack`:
        [r (n), o] with quantization, then [α, β] with the filter."""
        parts = []
        if self.quantize:
            parts += [self.resolution(desc), [ROUNDINGS[self.encoder_rounding]]]
        if self.filter:
            parts.append(self.filter_coefficients(Ts))
        return np.concatenate([np.ravel(np.asarray(p, dtype=float)) for p in parts]) if parts else np.zeros(0)

    def quantized(self, q: np.ndarray, desc: Any) -> np.ndarray:
        """q on the encoder grid (numpy; the same operations as the loop's): floor(q / r + o) r."""
        q = np.asarray(q, dtype=float)
        if not self.quantize:
            return q
        r = self.resolution(desc)
        return np.floor(q / r + ROUNDINGS[self.encoder_rounding]) * r

    def noise_samples(self, n_samples: int, m: int) -> np.ndarray:
        """The camera noise of samples 0 … n_samples − 1, (n_samples, m) [m]: σ_x times
        standard normal draws of ``numpy.random.default_rng(noise_seed)`` in row order (so the
        first k rows do not depend on n_samples)."""
        rng = np.random.default_rng(self.noise_seed)
        return self.noise_x * rng.standard_normal((int(n_samples), int(m)))

    # --- construction ---------------------------------------------------------------------
    @classmethod
    def preset(cls, name: str, desc: Any) -> SensingModel:
        """``"none"`` (ideal sensors) or ``"realistic"`` for the robot ``desc``: its published
        encoders if known (:data:`PUBLISHED_MOTOR_COUNTS`), else a
        :data:`MOTOR_ENCODER_COUNTS`-count motor encoder behind each geared joint (|G| ≠ 1),
        a :data:`DIRECT_ENCODER_COUNTS`-count joint encoder without a gear, a
        :data:`LINEAR_SCALE_COUNTS` counts-per-metre scale on a prismatic joint; nearest
        rounding; f_c = :data:`REALISTIC_CUTOFF`; σ_x = :data:`REALISTIC_NOISE_X`, seed 0; delay on."""
        if name == "none":
            return cls()
        if name != "realistic":
            raise SensingError(f"preset: must be one of {list(PRESETS)}, got {name!r}")
        return cls(
            encoder_counts=realistic_encoder_counts(desc),
            encoder_rounding="nearest",
            velocity_cutoff=REALISTIC_CUTOFF,
            noise_x=REALISTIC_NOISE_X,
            delay=True,
        )

    @classmethod
    def from_mapping(cls, data: Mapping[str, Any], desc: Any, base: SensingModel | None = None) -> SensingModel:
        """``base`` (None: the mapping's ``preset``, else ideal sensors) with the keys of
        ``data`` (:data:`TABLE_KEYS`; ``encoder_counts`` and ``velocity_cutoff`` may be
        ``"off"``) applied, checked for ``desc``."""
        unknown = sorted(set(data) - set(TABLE_KEYS))
        if unknown:
            raise SensingError(f"{unknown[0]}: unknown sensing key (known: {', '.join(TABLE_KEYS)})")
        model = base if base is not None else cls()
        if "preset" in data:
            model = cls.preset(data["preset"], desc)
        changes = {k: (None if v == "off" else v) for k, v in data.items() if k != "preset"}
        if isinstance(changes.get("encoder_counts"), int | float) and not isinstance(changes["encoder_counts"], bool):
            changes["encoder_counts"] = (changes["encoder_counts"],)
        for key in ("noise_x",):
            if key in changes and changes[key] is None:
                changes[key] = 0.0
        return replace(model, **changes).for_robot(desc)

    @classmethod
    def from_toml(cls, path: str | Path, desc: Any) -> SensingModel | None:
        """The ``[sensing]`` table of the TOML file ``path`` (None when it has none)."""
        from annsym.budget import read_limited

        data = tomllib.loads(read_limited(path, "toml").decode("utf-8"))
        table = data.get("sensing")
        if table is None:
            return None
        if not isinstance(table, dict):
            raise SensingError(f"config {path}: sensing: must be a table [sensing]")
        try:
            return cls.from_mapping(table, desc)
        except SensingError as exc:
            raise SensingError(f"config {path}: [sensing] {exc}") from exc


def _number(v: object) -> bool:
    return isinstance(v, int | float) and not isinstance(v, bool)


def prismatic_joints(desc: Any) -> np.ndarray:
    """(n,) bool: which actuated joints of ``desc`` (DH table or chain) are prismatic."""
    if hasattr(desc, "dh"):
        return np.array([link.prismatic for link in desc.dh[: desc.n]], dtype=bool)
    return np.array([j.type == "prismatic" for j in desc.joints if j.actuated], dtype=bool)


def realistic_encoder_counts(desc: Any) -> tuple[float, ...]:
    """Counts per revolution (or per metre) of the realistic preset's encoders (:meth:`SensingModel.preset`)."""
    gears = [abs(d.gear_ratio) for d in desc.drives]
    motor = PUBLISHED_MOTOR_COUNTS.get(desc.name, (float(MOTOR_ENCODER_COUNTS),) * desc.n)
    out = []
    for i, prismatic in enumerate(prismatic_joints(desc)):
        if prismatic:
            out.append(LINEAR_SCALE_COUNTS)
        elif gears[i] != 1.0:
            out.append(motor[i] * gears[i])
        else:
            out.append(float(DIRECT_ENCODER_COUNTS))
    return tuple(out)


def sensing_columns(n: int, m: int) -> list[str]:
    """Log columns added when sensing is on, after :func:`annsym.closed_loop.log_columns`: the
    measured q_m [rad or m], q̇_m, x_m [m] the controller read at the row's sample, and the τ it
    computed there (``tau`` is then the τ the plant applied over that sample)."""
    groups = (("q_meas", n), ("qd_meas", n), ("x_meas", m), ("tau_cmd", n))
    return [f"{name}_{i + 1}" for name, k in groups for i in range(k)]


def state_size(model: SensingModel, n: int) -> int:
    """Entries the sensing model adds to the closed-loop state: [q_m,(k−1), v_(k−1)] with the
    filter, [τ_(k−1)] with the delay."""
    return (2 * n if model.filter else 0) + (n if model.delay else 0)


def param_size(model: SensingModel, n: int) -> int:
    """Entries of :meth:`SensingModel.runtime_vector`."""
    return (n + 1 if model.quantize else 0) + (2 if model.filter else 0)


def initial_state(model: SensingModel, desc: Any, q0: np.ndarray) -> np.ndarray:
    """The sensing state at t = 0: (q_m(0), 0) for the filter, τ = 0 for the delay."""
    n = desc.n
    parts = []
    if model.filter:
        parts += [model.quantized(q0, desc), np.zeros(n)]
    if model.delay:
        parts.append(np.zeros(n))
    return np.concatenate(parts) if parts else np.zeros(0)


def measure(
    model: SensingModel, q: ca.MX, qd: ca.MX, x: ca.MX, state: ca.MX, params: ca.MX, noise: ca.MX | None
) -> tuple[dict[str, ca.MX], dict[str, ca.MX]]:
    """The measured (q_m, q̇_m, x_m) from the true (q, q̇, x) at one sample (symbolic), and the
    filter's next state. ``state``: :func:`state_size` entries (the delay's τ is the caller's);
    ``params``: :meth:`SensingModel.runtime_vector`; ``noise``: this sample's n_k (m,) or None.
    Returns ({"q", "qd", "x"}, {"q_prev", "v"} (empty without the filter))."""
    n = q.shape[0]
    k = 0
    q_m = q
    if model.quantize:
        r, o = params[:n], params[n]
        q_m = ca.floor(q / r + o) * r
        k = n + 1
    qd_m, nxt = qd, {}
    if model.filter:
        alpha, beta = params[k], params[k + 1]
        q_prev, v = state[:n], state[n : 2 * n]
        qd_m = alpha * v + beta * (q_m - q_prev)
        nxt = {"q_prev": q_m, "v": qd_m}
    x_m = x + noise if noise is not None else x
    return {"q": q_m, "qd": qd_m, "x": x_m}, nxt


__all__ = [
    "PRESETS",
    "SensingError",
    "SensingModel",
    "initial_state",
    "measure",
    "param_size",
    "prismatic_joints",
    "realistic_encoder_counts",
    "sensing_columns",
    "state_size",
]
