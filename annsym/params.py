"""Controller parameters (Section 5 of the paper, SPEC §6) as a frozen, validated object.

Keys are named after the paper's symbols. Vectors that are diagonals of gain matrices are
given as their diagonals; a scalar is accepted for any of them and broadcast. Defaults are
the paper's Section 5 values and, where the paper is silent, SPEC §6's documented choices
(Γ_w1 = Γ_v1 = 10·I, and the sampled controller's rate ``sample_rate``).
"""

from __future__ import annotations

import difflib
import math
import tomllib
from dataclasses import asdict, dataclass, field, fields, replace
from pathlib import Path
from typing import Any

import numpy as np

from annsym.layout import RULES, param_inputs, rule_holds, ruled_params
from annsym.robots.description import RobotDescription


class ParameterError(ValueError):
    """An invalid parameter value: the message names the parameter and the rule."""


@dataclass(frozen=True)
class ControllerParams:
    """Parameters of the controller (eqs. 15, 18, 23) and update laws (eqs. 25–29).

    Gains: ``K1`` (m) diag of K1 [1/s]; ``K2`` (n) diag of K2 [N m s/rad]; ``lambda_``
    (n) the null-space term λ [rad/s] (TOML key ``lambda``); ``gamma_beta`` (p) diag of
    Γ_β; ``gamma_w`` (N_h+1) diag of Γ_w1; ``gamma_v`` (N_i+1) diag of Γ_v1.
    Bounds: ``W_m``, ``V_m`` (29); ``phi_lo``, ``phi_hi`` (p) [m] the box of (25), (28).
    Robust term (23): ``delta_M`` δ_M1 [N m], ``epsilon`` ε1, ``k_u``.
    ``N_h`` hidden neurons; ``phi0`` (p) [m] φ̂_J(0).
    Initial weights: ``init`` "zero" (paper) or "random" (V̂1(0) uniform in
    ±``init_scale``, seeded by ``seed``; Ŵ1(0) = 0). ``sample_rate`` [Hz] of the sampled
    controller **(choice)**: 4 kHz. The robust term (23) has slope 2 k_u δ_M1² / ε1 ≈ 2228
    N m s/rad at e2 = 0; with K2 and joint 3's inertia (≈ 0.94 kg m²) the held-torque loop
    becomes unstable (a limit cycle of τ3) below ≈ 1.2 kHz — measured: 1 kHz chatters,
    1.5 kHz does not (``python -m sim.rate_study``). 4 kHz leaves a factor 2.7.
    Singular Ĵ **(choice, not in the paper)**: below a normalised manipulability
    ``dls_threshold`` q̇_d of (15) is computed by damped least squares with a damping that
    grows to ``dls_damping`` (relative to the Jacobian's RMS singular value) at Ĵ = 0; see
    :meth:`annsym.controller.ControllerBuilder.desired_joint_velocity`.
    Redundant arms (n > m) only: the posture term λ = ``lambda`` − ``k_lambda``∘(q − ``q_rest``)
    of (15) **(choice, SPEC §8)**; ``k_lambda`` [1/s] ≥ 0 (0: λ = ``lambda``, the paper's
    constant term), ``q_rest`` [rad] (None: the scenario's initial configuration q(0)).
    Actuator limits **(addition, SPEC §9; not in the paper)**: ``tau_max`` (n) [N m] clips τ
    of (18) to [−τ_max, τ_max]; ``dtau_max`` (n) [N m/s] limits its change to dtau_max·Ts per
    sample (sampled form only). +inf (the default) is no limit, so the paper's results are
    unchanged; ``tau_max = "effort"`` takes the robot description's effort limits (a URDF's
    ``<limit effort>``). ``anti_windup`` ∈ [0, 1] scales the hold of a limited joint's error
    in the update laws (1: full hold, 0: none), see
    :meth:`annsym.controller.ControllerBuilder.hold`.
    """

    K1: tuple[float, ...] = (5.0, 5.0, 5.0)
    K2: tuple[float, ...] = (50.0, 50.0, 50.0)
    lambda_: tuple[float, ...] = (0.0, 0.0, 0.0)
    gamma_beta: tuple[float, ...] = (2.0, 2.0, 2.0, 2.0)
    gamma_w: float | tuple[float, ...] = 10.0
    gamma_v: float | tuple[float, ...] = 10.0
    N_h: int = 60
    W_m: float = 1000.0
    V_m: float = 1000.0
    delta_M: float = 20.0
    epsilon: float = 0.1
    k_u: float = 0.2785
    phi_lo: tuple[float, ...] = (0.0, 0.0, 0.0, 0.0)
    phi_hi: tuple[float, ...] = (0.5, 0.5, 0.5, 0.5)
    phi0: tuple[float, ...] = (0.1, 0.1, 0.1, 0.1)
    init: str = "zero"
    init_scale: float = 0.5
    seed: int = 0
    sample_rate: float = 4000.0
    dls_threshold: float = 0.01
    dls_damping: float = 0.1
    k_lambda: float | tuple[float, ...] = 0.0
    q_rest: tuple[float, ...] | None = None
    tau_max: float | tuple[float, ...] | str = math.inf
    dtau_max: float | tuple[float, ...] = math.inf
    anti_windup: float = 1.0
    extra: dict[str, Any] = field(default_factory=dict, compare=False, repr=False)

    def __post_init__(self) -> None:
        # vectors: a scalar is kept as a float and broadcast when sized for a robot
        if not _is_effort(self.tau_max):
            object.__setattr__(self, "tau_max", _vector_or_scalar("tau_max", self.tau_max))
        for name in (*VECTOR_FIELDS, "q_rest"):
            value = getattr(self, name)
            if value is not None or name != "q_rest":
                object.__setattr__(self, name, _vector_or_scalar(name, value, scalar=name != "q_rest"))
        for name in SCALAR_FIELDS:
            object.__setattr__(self, name, _number(name, getattr(self, name)))
        for name in ("N_h", "seed"):
            object.__setattr__(self, name, _integer(name, getattr(self, name)))
        if not isinstance(self.init, str):
            raise ParameterError(f"init: must be 'zero' or 'random', got {self.init!r}")
        if self.q_rest is not None:
            _all_finite("q_rest", self.q_rest)
        k_lam = np.atleast_1d(np.asarray(self.k_lambda, dtype=float))
        if not np.all(np.isfinite(k_lam)) or np.any(k_lam < 0):
            raise ParameterError(f"k_lambda: must be finite and >= 0, got {self.k_lambda}")
        _positive_int("N_h", self.N_h)
        for name in ("K1", "K2", "gamma_beta", "gamma_w", "gamma_v"):
            _all_positive(name, getattr(self, name), "positive definite (every entry > 0)")
        scalars = ("W_m", "V_m", "delta_M", "epsilon", "k_u", "init_scale", "sample_rate")
        scalars += ("dls_threshold", "dls_damping")
        for name in scalars:
            _all_positive(name, getattr(self, name), "> 0")
        # The generated C (double) rejects values whose reciprocals or squares lose meaning;
        # reject them here too, so that a parameter file means the same in both.
        tiny, eps = np.finfo(float).tiny, np.finfo(float).eps
        for name in ("gamma_w", "gamma_v"):
            if np.any(np.asarray(getattr(self, name), dtype=float) < tiny):
                raise ParameterError(f"{name}: must be >= {tiny:.3g} (its reciprocal must be finite)")
        for name in ("W_m", "V_m"):
            if getattr(self, name) < tiny / eps:
                raise ParameterError(f"{name}: must be >= {tiny / eps:.3g}")
        for name in ("dls_threshold", "dls_damping"):
            if getattr(self, name) < 16 * np.sqrt(eps):
                raise ParameterError(f"{name}: must be >= {16 * np.sqrt(eps):.3g} (below that it is rounding noise)")
        _all_finite("lambda", self.lambda_)
        lo, hi, phi0 = (np.atleast_1d(np.array(getattr(self, k))) for k in ("phi_lo", "phi_hi", "phi0"))
        _all_finite("phi_lo", lo)
        _all_finite("phi_hi", hi)
        if len({len(v) for v in (lo, hi, phi0) if len(v) > 1}) > 1:
            raise ParameterError("phi_lo, phi_hi, phi0: must have the same length p")
        if np.any(lo > hi):
            raise ParameterError("phi_lo: must be <= phi_hi entry by entry")
        if np.any(phi0 < lo) or np.any(phi0 > hi) or not np.all(np.isfinite(phi0)):
            raise ParameterError(f"phi0: must lie in [phi_lo, phi_hi] (eq. 28), got {phi0}")
        if self.init not in ("zero", "random"):
            raise ParameterError(f"init: must be 'zero' or 'random', got {self.init!r}")
        if self.seed < 0:
            raise ParameterError(f"seed: must be an integer >= 0, got {self.seed!r}")
        for port in ruled_params():
            value = getattr(self, port.name)
            if not _is_effort(value) and not rule_holds(port.rule, value):
                extra = '; or "effort" (the robot\'s effort limits)' if port.name == "tau_max" else ""
                raise ParameterError(f"{port.name}: must be {RULES[port.rule]}{extra}, got {value}")

    # --- sizes -------------------------------------------------------------------------
    def sizes(self, desc: RobotDescription) -> dict[str, int]:
        """Structural sizes for robot ``desc``: n, m, p, N_h, N_i (= 4m + n), N_z = N_i + 1."""
        n, m, p = desc.n, desc.m, desc.p
        return {"n": n, "m": m, "p": p, "N_h": self.N_h, "N_i": 4 * m + n, "N_z": 4 * m + n + 1}

    def check_for(self, desc: RobotDescription) -> None:
        """Raise :class:`ParameterError` unless every vector has the size ``desc`` needs."""
        sz = self.sizes(desc)
        want = {
            "K1": sz["m"],
            "K2": sz["n"],
            "lambda": sz["n"],
            "gamma_beta": sz["p"],
            "phi_lo": sz["p"],
            "phi_hi": sz["p"],
            "phi0": sz["p"],
            "gamma_w": sz["N_h"] + 1,
            "gamma_v": sz["N_z"],
            "k_lambda": sz["n"],
            "q_rest": sz["n"],
            "tau_max": sz["n"],
            "dtau_max": sz["n"],
        }
        if _is_effort(self.tau_max) and len(desc.effort_limits) != sz["n"]:
            raise ParameterError(
                f'tau_max: "effort" needs effort limits in the robot description; {desc.name} has none'
            )
        for key, size in want.items():
            value = getattr(self, _attr(key))
            if value is None or np.isscalar(value) or _is_effort(value):
                continue
            if len(value) != size:
                raise ParameterError(
                    f"{key}: needs {size} entries for {desc.name} with N_h = {self.N_h}, got {len(value)}"
                )

    def runtime_vectors(self, desc: RobotDescription) -> dict[str, np.ndarray]:
        """The runtime parameter inputs of the controller Functions, by name (see
        :func:`annsym.layout.param_inputs`), scalars broadcast to full diagonals; ``q_rest``
        None gives zeros (:meth:`annsym.scenario.Scenario.runtime_vectors` puts q(0) there)."""
        self.check_for(desc)
        sz = self.sizes(desc)

        def diag(value: float | tuple[float, ...], size: int) -> np.ndarray:
            return np.full(size, float(value)) if np.isscalar(value) else np.array(value)

        vectors = {
            "K1": diag(self.K1, sz["m"]),
            "K2": diag(self.K2, sz["n"]),
            "lambda": diag(self.lambda_, sz["n"]),
            "gamma_beta": diag(self.gamma_beta, sz["p"]),
            "gamma_w": diag(self.gamma_w, sz["N_h"] + 1),
            "gamma_v": diag(self.gamma_v, sz["N_z"]),
            "W_m": np.array([self.W_m]),
            "V_m": np.array([self.V_m]),
            "delta_M": np.array([self.delta_M]),
            "epsilon": np.array([self.epsilon]),
            "k_u": np.array([self.k_u]),
            "phi_lo": diag(self.phi_lo, sz["p"]),
            "phi_hi": diag(self.phi_hi, sz["p"]),
            "dls_threshold": np.array([self.dls_threshold]),
            "dls_damping": np.array([self.dls_damping]),
            "k_lambda": diag(self.k_lambda, sz["n"]),
            "q_rest": np.array(self.q_rest) if self.q_rest is not None else np.zeros(sz["n"]),
            "tau_max": np.array(desc.effort_limits, dtype=float)
            if _is_effort(self.tau_max)
            else diag(self.tau_max, sz["n"]),  # type: ignore[arg-type]
            "dtau_max": diag(self.dtau_max, sz["n"]),
            "anti_windup": np.array([self.anti_windup]),
        }
        return {port.name: vectors[port.name] for port in param_inputs(sz)}

    def initial_state(self, desc: RobotDescription) -> dict[str, np.ndarray]:
        """φ̂_J(0) (p), Ŵ1(0) (n×(N_h+1)), V̂1(0) (N_h×N_z), checked against (28)–(29)."""
        sz = self.sizes(desc)
        W0 = np.zeros((sz["n"], sz["N_h"] + 1))
        V0 = np.zeros((sz["N_h"], sz["N_z"]))
        if self.init == "random":
            rng = np.random.default_rng(self.seed)
            V0 = rng.uniform(-self.init_scale, self.init_scale, V0.shape)
        phi0 = np.full(sz["p"], self.phi0) if np.isscalar(self.phi0) else np.array(self.phi0)
        state = {"phi_hat": phi0, "W": W0, "V": V0}
        self.check_initial_state(desc, state)
        return state

    def check_initial_state(self, desc: RobotDescription, state: dict[str, np.ndarray]) -> None:
        """Raise :class:`ParameterError` unless (28), (29a) and (29b) hold for ``state``."""
        vec = self.runtime_vectors(desc)
        phi = np.asarray(state["phi_hat"], dtype=float)
        if np.any(phi < vec["phi_lo"]) or np.any(phi > vec["phi_hi"]):
            raise ParameterError("phi0: initial estimate violates (28) phi_lo <= phi0 <= phi_hi")
        for key, gamma, bound, eq in (("W", "gamma_w", "W_m", "29a"), ("V", "gamma_v", "V_m", "29b")):
            M = np.asarray(state[key], dtype=float)
            if not np.all(np.isfinite(M)):
                raise ParameterError(f"{key}0: initial weights must be finite")
            tr = weighted_trace(M, vec[gamma])
            if tr > vec[bound][0]:
                raise ParameterError(
                    f"{key}0: Tr({key}0 Γ⁻¹ {key}0ᵀ) = {tr:.6g} exceeds {bound} = "
                    f"{vec[bound][0]:.6g} (eq. {eq}); lower init_scale or raise {bound}"
                )

    # --- serialisation -----------------------------------------------------------------
    def to_dict(self) -> dict[str, Any]:
        """Plain dict with the paper's key names (``lambda`` rather than ``lambda_``)."""
        d = asdict(self)
        d.pop("extra")
        d["lambda"] = d.pop("lambda_")
        return {k: (list(v) if isinstance(v, tuple) else v) for k, v in d.items()}

    def with_values(self, **changes: Any) -> ControllerParams:
        """A copy with ``changes`` applied (paper key names accepted)."""
        if "lambda" in changes:
            changes["lambda_"] = changes.pop("lambda")
        return replace(self, **changes)

    @classmethod
    def for_robot(cls, desc: RobotDescription, **overrides: Any) -> ControllerParams:
        """The paper's gains sized for robot ``desc`` (φ box and φ̂(0) from its data)."""
        n, m, p = desc.n, desc.m, desc.p
        base = {
            "K1": (5.0,) * m,
            "K2": (50.0,) * n,
            "lambda": (0.0,) * n,
            "gamma_beta": (2.0,) * p,
            "phi_lo": desc.phi_lo,
            "phi_hi": desc.phi_hi,
            "phi0": desc.phi0,
        }
        base.update(overrides)
        return cls().with_values(**base)

    @classmethod
    def from_mapping(cls, values: dict[str, Any], base: ControllerParams | None = None) -> ControllerParams:
        """Parameters from a mapping of paper key names; unknown keys are an error with a
        suggestion of the nearest known key."""
        known = parameter_keys()
        for key in values:
            if key not in known:
                hint = difflib.get_close_matches(key, known, n=1)
                extra = f"; did you mean {hint[0]!r}?" if hint else ""
                raise ParameterError(f"{key}: unknown parameter{extra}")
        return (base or cls()).with_values(**values)

    @classmethod
    def from_toml(cls, path: str | Path, base: ControllerParams | None = None) -> ControllerParams:
        """Parameters from a TOML file whose top-level keys are paper key names, or whose
        ``[controller]`` table holds them (then nothing else may stand beside it but the
        ``[sensing]`` table, :meth:`annsym.sensing.SensingModel.from_toml`). Every error names
        the file and the key."""
        from annsym.budget import BudgetError, read_limited

        try:
            raw = read_limited(path, "toml")
        except OSError as exc:
            raise ParameterError(f"config: cannot read {path}: {exc.strerror or exc}") from exc
        except BudgetError as exc:
            raise ParameterError(f"config: {exc}") from exc
        try:
            text = raw.decode("utf-8")
        except UnicodeDecodeError as exc:
            line = raw[: exc.start].count(b"\n") + 1
            raise ParameterError(f"config: {path} is not UTF-8 text (byte {exc.start + 1}, line {line})") from exc
        try:
            data = tomllib.loads(text)
        except tomllib.TOMLDecodeError as exc:
            raise ParameterError(f"config: {path} is not valid TOML: {exc}") from exc
        data.pop("sensing", None)  # the sensors' table: annsym.sensing.SensingModel.from_toml
        if "controller" in data:
            others = sorted(k for k in data if k != "controller")
            if not isinstance(data["controller"], dict):
                raise ParameterError(f"config {path}: controller: must be a table [controller] of parameters")
            if others:
                raise ParameterError(
                    f"config {path}: {', '.join(others)}: not allowed beside the [controller] table "
                    "(put every parameter inside [controller], or drop the table and write them at the top level)"
                )
            data = data["controller"]
        tables = sorted(k for k, v in data.items() if isinstance(v, dict) and k not in parameter_keys())
        if tables:
            raise ParameterError(
                f"config {path}: [{tables[0]}]: unknown table; a config holds controller parameters only "
                "(top-level keys or one [controller] table); simulation settings are command-line options"
            )
        try:
            return cls.from_mapping(data, base)
        except ParameterError as exc:
            raise ParameterError(f"config {path}: {exc}") from exc


def parameter_keys() -> list[str]:
    """All accepted parameter names (paper spelling)."""
    return ["lambda" if f.name == "lambda_" else f.name for f in fields(ControllerParams) if f.name != "extra"]


def weighted_trace(M: np.ndarray, gamma_diag: np.ndarray) -> float:
    """Tr(M Γ⁻¹ Mᵀ) for diagonal Γ = diag(gamma_diag) (eqs. 26–29)."""
    return float(np.sum(M**2 / np.asarray(gamma_diag)[None, :]))


def _attr(key: str) -> str:
    return "lambda_" if key == "lambda" else key


#: fields that are vectors (diagonals of gain matrices, bounds): a scalar is broadcast
VECTOR_FIELDS = (
    "K1",
    "K2",
    "lambda_",
    "gamma_beta",
    "gamma_w",
    "gamma_v",
    "phi_lo",
    "phi_hi",
    "phi0",
    "k_lambda",
    "dtau_max",
)
#: ``tau_max = "effort"``: the robot description's effort limits
EFFORT = "effort"


def _is_effort(value: Any) -> bool:
    return isinstance(value, str) and value == EFFORT


#: fields that are one number
SCALAR_FIELDS = (
    "W_m",
    "V_m",
    "delta_M",
    "epsilon",
    "k_u",
    "init_scale",
    "sample_rate",
    "dls_threshold",
    "dls_damping",
    "anti_windup",
)


def _is_number(value: Any) -> bool:
    return isinstance(value, int | float | np.integer | np.floating) and not isinstance(value, bool | np.bool_)


def _type_name(value: Any) -> str:
    return f"{value!r} ({type(value).__name__})"


def _number(name: str, value: Any) -> float:
    """``value`` as a float; booleans, strings, dates, None and vectors are refused."""
    if not _is_number(value):
        raise ParameterError(f"{_key(name)}: must be a number, got {_type_name(value)}")
    return float(value)


def _integer(name: str, value: Any) -> int:
    """``value`` as an int (numpy integers too); floats, booleans and strings are refused."""
    if isinstance(value, bool | np.bool_) or not isinstance(value, int | np.integer):
        raise ParameterError(f"{_key(name)}: must be an integer, got {_type_name(value)}")
    return int(value)


def _vector_or_scalar(name: str, value: Any, scalar: bool = True) -> float | tuple[float, ...]:
    """A number (kept, broadcast later, when ``scalar``) or a non-empty 1-D sequence of numbers."""
    if scalar and _is_number(value):
        return float(value)
    if isinstance(value, np.ndarray):
        value = value.tolist()
    if not isinstance(value, list | tuple):
        what = "a number or a list of numbers" if scalar else "a list of numbers"
        raise ParameterError(f"{_key(name)}: must be {what}, got {_type_name(value)}")
    if not value:
        raise ParameterError(f"{_key(name)}: must not be empty")
    bad = [v for v in value if not _is_number(v)]
    if bad:
        raise ParameterError(f"{_key(name)}: every entry must be a number, got {_type_name(bad[0])}")
    return tuple(float(v) for v in value)


def _key(name: str) -> str:
    return "lambda" if name == "lambda_" else name


def _all_positive(name: str, value: Any, rule: str) -> None:
    arr = np.atleast_1d(np.asarray(value, dtype=float))
    if not np.all(np.isfinite(arr)) or np.any(arr <= 0):
        raise ParameterError(f"{_key(name)}: must be {rule}, got {value}")


def _all_finite(name: str, value: Any) -> None:
    if not np.all(np.isfinite(np.asarray(value, dtype=float))):
        raise ParameterError(f"{name}: must be finite, got {value}")


def _positive_int(name: str, value: Any) -> None:
    if value < 1:
        raise ParameterError(f"{name}: must be an integer >= 1, got {value!r}")


__all__ = ["ControllerParams", "ParameterError", "parameter_keys", "weighted_trace"]
