"""The uncertain keys of a study: what each one is and how a drawn value is applied.

Every key is one entry of :data:`KEYS`: its size for a scenario, and an ``apply`` function
that records the drawn value's effect in a :class:`Changes` — on the controller parameters,
on the robot description of the plant (true φ_J, a payload, friction), on q(0) or on the
disturbance gain. From the collected changes come the :class:`annsym.scenario.Scenario` that
``annsym simulate`` runs for the sample (:meth:`Changes.scenario`) and the plant data θ of the
compiled study plant (:meth:`Changes.theta`, :mod:`study.plant`), so that the engine runs the
same plant without recompiling. Any controller parameter is a key too, as ``params.NAME``
(paper key names, e.g. ``params.delta_M``): new controller options (actuator limits, sensing)
become keys without code here; a new kind of change is one more entry of :data:`KEYS`.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from annsym.params import parameter_keys
from annsym.robots.chain import merge_inertias
from annsym.robots.description import LinkInertia
from annsym.scenario import Scenario


@dataclass
class Changes:
    """What the keys of one sample change, collected on top of ``base``: controller parameter
    changes (paper key names), the plant's robot description, q(0) [rad], a factor on the
    disturbance gain, and the plant data of the study plant (true φ_J [m], payload [kg],
    friction scale per joint)."""

    base: Scenario
    params: dict[str, Any] = field(default_factory=dict)
    robot: Any = None
    q0: np.ndarray | None = None
    disturbance_factor: float = 1.0
    phi_true: np.ndarray | None = None
    payload: float = 0.0
    friction_scale: np.ndarray | None = None

    def __post_init__(self) -> None:
        desc = self.base.robot
        self.robot = desc if self.robot is None else self.robot
        self.q0 = np.array(self.base.q0) if self.q0 is None else self.q0
        self.phi_true = np.array(desc.phi_true) if self.phi_true is None else self.phi_true
        self.friction_scale = np.ones(desc.n) if self.friction_scale is None else self.friction_scale

    @property
    def disturbance_gain(self) -> float:
        """The gain of the base's disturbance waveform."""
        return self.base.disturbance_gain * self.disturbance_factor

    def theta(self) -> np.ndarray:
        """The study plant's θ (:class:`study.plant.ThetaLayout`)."""
        return np.concatenate([self.phi_true, [self.payload], self.friction_scale])

    def scenario(self, *, keep_disturbance: bool = True) -> Scenario:
        """The sample's scenario: the reference and the disturbance waveform stay the base's (a
        robot without a preset would otherwise derive them again from the changed model).
        ``keep_disturbance`` is kept for callers; the base's per-joint scale is always carried
        (:attr:`annsym.scenario.Scenario.disturbance`), which is what the engine runs."""
        del keep_disturbance
        base = self.base
        params = base.params.with_values(**self.params) if self.params else base.params
        return Scenario(
            robot=self.robot,
            params=params,
            trajectory=base.trajectory,
            q0=tuple(float(v) for v in self.q0),
            disturbance_gain=self.disturbance_gain,
            friction=base.friction,
            disturbance=base.disturbance_scale,
        )


@dataclass(frozen=True)
class Key:
    """One uncertain quantity: ``size(scenario)`` entries of a drawn value (1: a scalar),
    ``apply(changes, value)`` records its effect; ``integer``: drawn values are integers;
    ``unit`` and ``doc`` describe it."""

    name: str
    doc: str
    unit: str
    size: Callable[[Scenario], int]
    apply: Callable[[Changes, np.ndarray], None]
    integer: bool = False


def _scalar(_: Scenario) -> int:
    return 1


def with_payload(link: LinkInertia, mass: float) -> LinkInertia:
    """``link`` with a point mass ``mass`` [kg] at its frame's origin (parallel-axis theorem)."""
    if mass == 0:
        return link
    m, com, tensor = merge_inertias(
        [(link.mass, np.array(link.com), link.tensor), (mass, np.zeros(3), np.zeros((3, 3)))]
    )
    return LinkInertia.from_tensor(m, tuple(com), tensor)


def _phi_error(c: Changes, e: np.ndarray) -> None:
    desc = c.robot
    c.phi_true = np.array(c.base.robot.phi_true) * (1.0 + e)
    true = tuple(float(v) for v in c.phi_true)
    # the description's box only has to hold its true values (the controller's box is in params)
    lo = tuple(min(a, b) for a, b in zip(desc.phi_lo, true, strict=True))
    hi = tuple(max(a, b) for a, b in zip(desc.phi_hi, true, strict=True))
    c.robot = dataclasses.replace(desc, phi_true=true, phi_lo=lo, phi_hi=hi)


def _payload(c: Changes, v: np.ndarray) -> None:
    c.payload = float(v[0])
    if c.payload != 0.0:  # on the tip link: its frame's origin is the tip point
        c.robot = dataclasses.replace(c.robot, links=(*c.robot.links[:-1], with_payload(c.robot.links[-1], c.payload)))


def _friction_scale(c: Changes, v: np.ndarray) -> None:
    s = float(v[0])
    c.friction_scale = np.full(c.base.robot.n, s)
    if s != 1.0:
        drives = tuple(
            dataclasses.replace(d, viscous=s * d.viscous, coulomb_pos=s * d.coulomb_pos, coulomb_neg=s * d.coulomb_neg)
            for d in c.robot.drives
        )
        c.robot = dataclasses.replace(c.robot, drives=drives)


def _disturbance_scale(c: Changes, v: np.ndarray) -> None:
    c.disturbance_factor *= float(v[0])


def _init_seed(c: Changes, v: np.ndarray) -> None:
    if v[0] >= 0:
        c.params.update(init="random", seed=int(v[0]))


def _q0_offset(c: Changes, v: np.ndarray) -> None:
    c.q0 = c.q0 + v


def _param(name: str) -> Callable[[Changes, np.ndarray], None]:
    def apply(c: Changes, v: np.ndarray) -> None:
        c.params[name] = tuple(float(x) for x in v) if v.size > 1 else float(v[0])

    return apply


def _gain_scale(gain: str) -> Callable[[Changes, np.ndarray], None]:
    def apply(c: Changes, v: np.ndarray) -> None:
        c.params[gain] = tuple(float(v[0]) * c.base.runtime_vectors()[gain])

    return apply


KEYS: dict[str, Key] = {
    k.name: k
    for k in (
        Key(
            "phi_error",
            "relative error of the plant's true kinematic parameters: phi_J = nominal (1 + e); "
            "the controller's estimate phi_hat(0) and box unchanged",
            "-",
            lambda s: s.robot.p,
            _phi_error,
        ),
        Key("payload", "point mass at the tip (origin of the last frame) of the plant", "kg", _scalar, _payload),
        Key("friction_scale", "factor on the plant's viscous and Coulomb friction", "-", _scalar, _friction_scale),
        Key("disturbance_scale", "factor on tau_ed(t) (the disturbance gain)", "-", _scalar, _disturbance_scale),
        Key(
            "init_seed", "seed of random initial weights V1(0); -1: the scenario's own", "-", _scalar, _init_seed, True
        ),
        Key("q0_offset", "offset of the initial joint configuration q(0)", "rad", lambda s: s.robot.n, _q0_offset),
        Key("sample_rate", "controller sample rate", "Hz", _scalar, _param("sample_rate")),
        Key("K1_scale", "factor on the gain K1 (15)", "-", _scalar, _gain_scale("K1")),
        Key("K2_scale", "factor on the gain K2 (18)", "-", _scalar, _gain_scale("K2")),
    )
}

#: prefix of the keys that set a controller parameter directly
PARAMS_PREFIX = "params."
#: controller parameters that are not keys: structural (N_h) or covered by init_seed
NOT_KEYS = ("N_h", "init", "seed")


def key_names() -> list[str]:
    """Every accepted key: :data:`KEYS` and ``params.NAME`` for each controller parameter."""
    return [*KEYS, *(PARAMS_PREFIX + k for k in parameter_keys() if k not in NOT_KEYS)]


def key(name: str) -> Key:
    """The :class:`Key` called ``name`` (``params.NAME`` included)."""
    if name in KEYS:
        return KEYS[name]
    param = name.removeprefix(PARAMS_PREFIX)

    def size(s: Scenario) -> int:
        value = getattr(s.params, "lambda_" if param == "lambda" else param)
        return 1 if value is None or np.isscalar(value) else len(value)

    return Key(name, f"the controller parameter {param}", "", size, _param(param))


def key_size(name: str, scenario: Scenario) -> int:
    """Entries of a value of key ``name`` for ``scenario``."""
    return key(name).size(scenario)


def key_is_integer(name: str) -> bool:
    return name in KEYS and KEYS[name].integer


def changes_for(base: Scenario, values: dict[str, Any]) -> Changes:
    """The changes of one sample: every key of ``values`` (name -> value) applied, in name order."""
    changes = Changes(base)
    for name in sorted(values):
        key(name).apply(changes, np.atleast_1d(np.asarray(values[name], dtype=float)))
    return changes


def scenario_for(base: Scenario, values: dict[str, Any], *, keep_disturbance: bool = True) -> Scenario:
    """The scenario ``annsym simulate`` runs for one sample (:meth:`Changes.scenario`)."""
    return changes_for(base, values).scenario(keep_disturbance=keep_disturbance)


__all__ = ["KEYS", "Changes", "Key", "changes_for", "key", "key_names", "key_size", "scenario_for", "with_payload"]
