"""The scenario: the one input of the registry, the simulation, the code generator and the tools.

A :class:`Scenario` is frozen, validated data — the robot (with its uncertain kinematic
parameters φ_J, their bounds and initial estimates), the controller parameters (gains, bounds,
N_h, the sample rate), the desired trajectory, the disturbance, the friction model of the plant
and the initial configuration. ``Scenario()`` is the paper's Section 5 on the PUMA 560.

Where a field is left ``None`` it is filled, in this order, from the robot's preset
(:mod:`annsym.robots.presets`) or derived from its model (:mod:`annsym.defaults`);
:attr:`Scenario.derived` lists what was derived. Two scenarios are equal when their resolved
fields are equal; :meth:`Scenario.structure` is the part that fixes compiled code (everything
but the runtime values of the parameters and the disturbance gain).
"""

from __future__ import annotations

import hashlib
import math
from dataclasses import dataclass, field, replace
from functools import cache
from typing import Any

import casadi as ca
import numpy as np

from annsym import defaults
from annsym.dynamics import FrictionModel
from annsym.kinematics import has_kinematics
from annsym.params import ControllerParams, ParameterError
from annsym.robot import RobotModel
from annsym.robots import DEFAULT_ROBOT
from annsym.robots.chain import ChainDescription
from annsym.robots.description import RobotDescription
from annsym.robots.presets import PRESETS
from annsym.sensing import SensingError, SensingModel
from annsym.trajectory import Trajectory, read_trajectory_csv, trajectory_key


class ScenarioError(ValueError):
    """An invalid scenario: the message names the field and the rule."""


#: the description types of annsym: frozen dataclasses whose repr lists every field, whose
#: model is built by annsym's own code (which every cache key hashes)
DESCRIPTION_TYPES = (RobotDescription, ChainDescription)
#: what every description offers (:class:`annsym.robots.common.ArmDescription`)
DESCRIPTION_ATTRIBUTES = (
    *("n", "m", "p", "name", "phi_names", "phi_true", "phi_lo", "phi_hi", "phi0", "task_axes", "gravity"),
    *("joint_ranges", "effort_limits", "velocity_limits", "joint_names", "drives", "links"),
)
#: the model Functions that a description of another type is keyed on: together they fix
#: everything compiled from the robot (forward dynamics: M, V q̇, G, F)
KEYED_FUNCTIONS = ("fk", "jacobian", "regressor", "forward_dynamics")


def robot_key(desc: Any, friction: FrictionModel) -> str:
    """What identifies the model of ``desc`` in a cache key: the SHA-256 of its repr for the
    types of :data:`DESCRIPTION_TYPES` (exactly), else of the serialized Functions
    :data:`KEYED_FUNCTIONS` of its model (another description type registers its own
    kinematics, and its repr is whatever its author wrote). ScenarioError if they cannot be
    serialized."""
    if type(desc) in DESCRIPTION_TYPES:
        return hashlib.sha256(repr(desc).encode()).hexdigest()
    model = robot_model(desc, friction)
    h = hashlib.sha256(type(desc).__qualname__.encode())
    for name in KEYED_FUNCTIONS:
        try:
            h.update(getattr(model, name).serialize().encode())
        except TypeError as exc:  # no kinematics registered for the type
            raise ScenarioError(f"robot: {type(desc).__name__} has no model ({exc}); use annsym.load_robot") from exc
        except RuntimeError as exc:
            raise ScenarioError(f"robot: its {name} Function cannot be serialized, so the cache cannot key it") from exc
    return h.hexdigest()


@cache
def robot_model(description: Any, friction: FrictionModel = FrictionModel()) -> RobotModel:  # noqa: B008 (frozen)
    """The symbolic model of ``description`` with ``friction`` (one per distinct pair)."""
    return RobotModel(description, friction)


@dataclass(frozen=True)
class Scenario:
    """One closed-loop experiment. Fields (units: SI):

    - ``robot``: a robot description (:class:`annsym.robots.RobotDescription` or a chain from
      :func:`annsym.robots.load_robot`), default the paper's PUMA 560;
    - ``params``: :class:`annsym.params.ControllerParams` (None: the paper's gains sized for
      the robot, φ box and φ̂(0) from its data);
    - ``trajectory``: a name among :meth:`trajectories` (None: the first, the robot's
      default), a CSV file (``*.csv``, :func:`annsym.trajectory.read_trajectory_csv`), a
      :class:`annsym.trajectory.Trajectory`, or any object whose ``function()`` returns a
      ``casadi.Function`` ``(t) -> (xd, xd_dot, xd_ddot)`` that can be serialized (it keys
      the compile cache: :func:`annsym.trajectory.trajectory_key`);
    - ``q0`` [rad]: initial joint configuration (q̇(0) = 0);
    - ``disturbance_gain`` [-]: multiplies τ_ed(t) (1 = the paper's; 0 = none);
    - ``friction``: the plant's friction model (:class:`annsym.dynamics.FrictionModel`);
    - ``sensing``: what the sensors report (:class:`annsym.sensing.SensingModel`; default ideal
      sensors, the paper's; the sampled form only);
    - ``disturbance``: per-joint scale [-] of the paper's waveforms τ_ed(t) (None: the robot's
      preset, else derived from its model, :func:`annsym.defaults.disturbance_scale`), e.g. to
      keep a base scenario's disturbance on a changed robot (a study's payload).
    """

    robot: Any = DEFAULT_ROBOT
    params: ControllerParams | None = None
    trajectory: str | Trajectory | None = None
    q0: tuple[float, ...] | None = None
    disturbance_gain: float = 1.0
    friction: FrictionModel = field(default_factory=FrictionModel)
    sensing: SensingModel = field(default_factory=SensingModel)
    disturbance: tuple[float, ...] | None = None
    #: names of the fields that were derived from the model (filled in by __post_init__)
    derived: tuple[str, ...] = field(default=(), compare=False, init=False)
    trajectory_name: str = field(default="", compare=False, init=False)
    #: what identifies the trajectory's Function in cache keys (:func:`annsym.trajectory.trajectory_key`)
    trajectory_key: str = field(default="", compare=False, init=False, repr=False)
    #: what identifies the robot's model in cache keys (:func:`robot_key`)
    robot_key: str = field(default="", compare=False, init=False, repr=False)

    def __post_init__(self) -> None:
        desc = self.robot
        for attr in DESCRIPTION_ATTRIBUTES:
            if not hasattr(desc, attr):
                raise ScenarioError(f"robot: not a robot description (no {attr!r}); use annsym.load_robot")
        if not has_kinematics(desc):
            raise ScenarioError(
                f"robot: no kinematics registered for {type(desc).__name__} (annsym.kinematics); use annsym.load_robot"
            )
        if not isinstance(self.friction, FrictionModel):
            raise ScenarioError(f"friction: must be a FrictionModel, got {type(self.friction).__name__}")
        gain = self.disturbance_gain
        if isinstance(gain, bool) or not isinstance(gain, int | float) or not math.isfinite(gain) or gain < 0:
            raise ScenarioError(f"disturbance_gain: must be a finite number >= 0, got {gain!r}")
        object.__setattr__(self, "disturbance_gain", float(gain))
        if not isinstance(self.sensing, SensingModel):
            raise ScenarioError(f"sensing: must be a SensingModel, got {type(self.sensing).__name__}")
        try:
            object.__setattr__(self, "sensing", self.sensing.for_robot(desc))
        except SensingError as exc:
            raise ScenarioError(f"sensing.{exc}") from exc
        preset = PRESETS.get(desc.name)
        # a planar chain's task axes are chosen by the loader (annsym.robots.urdf.planar_task_axes)
        derived: list[str] = ["task_axes"] if getattr(desc, "task_axes_rule", "") else []
        params = self.params
        if params is None:
            params = ControllerParams.for_robot(desc)
            if preset is None:
                params, names = _derived_params(desc, self.friction, params)
                derived += names
        elif not isinstance(params, ControllerParams):
            raise ScenarioError(f"params: must be a ControllerParams, got {type(params).__name__}")
        try:
            params.check_for(desc)
            params.initial_state(desc)
        except ParameterError as exc:
            raise ScenarioError(str(exc)) from exc
        object.__setattr__(self, "params", params)
        q0 = self.q0
        if q0 is None:
            if preset is not None:
                q0 = preset.q0
            else:
                q0, derived = defaults.initial_configuration(self.model), [*derived, "q0"]
        q0 = tuple(float(v) for v in np.ravel(np.asarray(q0, dtype=float)))
        if len(q0) != desc.n or not all(math.isfinite(v) for v in q0):
            raise ScenarioError(f"q0: needs {desc.n} finite joint values [rad], got {self.q0!r}")
        object.__setattr__(self, "q0", q0)
        traj = self.trajectory
        if isinstance(traj, str) and traj.lower().endswith(".csv"):
            try:
                traj = read_trajectory_csv(traj)
            except ValueError as exc:
                raise ScenarioError(str(exc)) from exc
        if traj is None or isinstance(traj, str):
            named = self.trajectories()
            name = traj if traj is not None else next(iter(named))
            if name not in named:
                raise ScenarioError(f"trajectory: {name!r} is not one of {sorted(named)} for {desc.name}")
            if preset is None:
                derived.append("trajectory")
            object.__setattr__(self, "trajectory_name", name)
            traj = named[name]
        else:
            object.__setattr__(self, "trajectory_name", str(getattr(traj, "name", "custom")))
        if isinstance(getattr(traj, "m", None), int) and traj.m != desc.m:
            raise ScenarioError(f"trajectory: has {traj.m} axes, {desc.name} has m = {desc.m} task axes")
        try:
            object.__setattr__(self, "trajectory_key", trajectory_key(traj, desc.m))
        except ValueError as exc:
            raise ScenarioError(str(exc)) from exc
        object.__setattr__(self, "robot_key", robot_key(desc, self.friction))
        object.__setattr__(self, "trajectory", traj)
        if self.disturbance is not None:
            scale = tuple(float(v) for v in np.ravel(np.asarray(self.disturbance, dtype=float)))
            if len(scale) != desc.n or not all(math.isfinite(v) and v >= 0 for v in scale):
                raise ScenarioError(f"disturbance: needs {desc.n} finite scales >= 0, got {self.disturbance!r}")
            object.__setattr__(self, "disturbance", scale)
        elif preset is None:
            derived.append("disturbance")
        object.__setattr__(self, "derived", tuple(derived))

    # --- the model --------------------------------------------------------------------------
    @property
    def model(self) -> RobotModel:
        """The robot's symbolic model with the plant's friction."""
        return robot_model(self.robot, self.friction)

    @property
    def n_hidden(self) -> int:
        return self.params.N_h

    @property
    def sample_rate(self) -> float:
        """Controller rate [Hz] of the sampled form."""
        return self.params.sample_rate

    @property
    def sizes(self) -> dict[str, int]:
        return self.params.sizes(self.robot)

    def trajectories(self) -> dict[str, Trajectory]:
        """The robot's named trajectories (its preset's, else derived), the default first."""
        preset = PRESETS.get(self.robot.name)
        if preset is not None:
            return dict(preset.trajectories)
        return dict(_derived_trajectories(self.robot, self.friction, self.q0))

    def trajectory_function(self) -> ca.Function:
        """``trajectory(t) -> xd, xd_dot, xd_ddot``."""
        return self.trajectory.function()

    @property
    def disturbance_scale(self) -> tuple[float, ...] | None:
        """Per-joint scale of the paper's waveforms (None: the paper's τ_ed as is)."""
        if self.disturbance is not None:
            return self.disturbance
        preset = PRESETS.get(self.robot.name)
        if preset is not None:
            return preset.disturbance_scale
        return _derived_disturbance_scale(self.robot, self.friction)

    # --- values -----------------------------------------------------------------------------
    def initial_state(self) -> dict[str, np.ndarray]:
        """q(0), q̇(0) = 0 and the adaptive state φ̂(0), Ŵ1(0), V̂1(0) (checked, (28)–(29))."""
        n = self.robot.n
        return {"q": np.array(self.q0), "qd": np.zeros(n), **self.params.initial_state(self.robot)}

    def runtime_vectors(self) -> dict[str, np.ndarray]:
        """The runtime parameter vectors of the controller Functions; the posture term's rest
        configuration (redundant arms) is q(0) unless the parameters give one."""
        vectors = self.params.runtime_vectors(self.robot)
        if "q_rest" in vectors and self.params.q_rest is None:
            vectors["q_rest"] = np.array(self.q0)
        return vectors

    def derived_report(self) -> dict[str, Any]:
        """What was derived from the model (``fields``: the names) and, where the controller
        parameters were, the rule and its numbers (:func:`annsym.defaults.rule_numbers`) —
        ``summary.json["derived_defaults"]``; JSON-able, SI units."""
        out: dict[str, Any] = {"fields": list(self.derived)}
        if "K2" in self.derived:
            out.update(defaults.rule_numbers(self.model, self.params.to_dict()))
        return out

    def stability_rate(self) -> float:
        """The lowest controller rate [Hz] at which the held torque is stable in the small
        (SPEC §8; :func:`annsym.defaults.stability_rate`) with these parameters."""
        vec = self.params.runtime_vectors(self.robot)
        p = self.params
        return defaults.stability_rate(self.model, vec["K2"], p.delta_M, p.epsilon, p.k_u)

    def plant_step_rule(self) -> dict:
        """The stiffness bound of the plant's friction on its RK4 step and its numbers (SPEC §7;
        :func:`annsym.defaults.plant_step_rule`); ``bound_s`` [s] is inf without friction."""
        return dict(_plant_step_rule(self.robot, self.friction))

    @property
    def description(self) -> str:
        """One line: robot, trajectory, disturbance, initial configuration."""
        preset = PRESETS.get(self.robot.name)
        origin = f"; {', '.join(preset.notes)}" if preset is not None and preset.notes else ""
        q0 = ", ".join(f"{v:g}" for v in self.q0)
        return (
            f"{self.robot.name}, trajectory {self.trajectory_name}, disturbance gain {self.disturbance_gain:g}, "
            f"q(0) = ({q0}) rad{origin}"
        )

    # --- identity ---------------------------------------------------------------------------
    def structure(self) -> dict[str, Any]:
        """What fixes compiled code (JSON-able): robot, friction, trajectory, disturbance shape,
        N_h. Runtime values (gains, bounds, the disturbance gain, q0) are not part of it, nor is the
        sensing model (the generated C takes it at run time; the Python rollout adds
        :meth:`annsym.sensing.SensingModel.structure` to its own key)."""
        return {
            "robot": self.robot.name,
            "robot_digest": self.robot_key,
            "friction": repr(self.friction),
            "trajectory": self.trajectory_key,
            "disturbance_scale": self.disturbance_scale,
            "N_h": self.params.N_h,
        }

    def with_values(self, **changes: Any) -> Scenario:
        """A copy with ``changes`` (fields of Scenario) applied and re-resolved."""
        return replace(self, **changes)

    def with_default_params(self) -> Scenario:
        """A copy whose controller parameters are the robot's own (its preset's, else derived
        from its model, as ``params=None`` resolves them) with this scenario's N_h: what every
        tree a command generates or compiles for itself holds (bench, the study engine, the
        firmware, soak, fuzz), so that its defaults are the scenario's, derived ones included."""
        default = replace(self, params=None)
        if default.params.N_h != self.params.N_h:
            default = default.with_params(N_h=self.params.N_h)
        return default

    def with_params(self, **changes: Any) -> Scenario:
        """A copy whose controller parameters have ``changes`` (paper key names) applied."""
        return replace(self, params=self.params.with_values(**changes))


@cache
def _derived_trajectories(desc: Any, friction: FrictionModel, q0: tuple[float, ...]) -> tuple:
    return defaults.derived_trajectories(robot_model(desc, friction), q0)


@cache
def _derived_params(desc: Any, friction: FrictionModel, paper: ControllerParams) -> tuple[ControllerParams, list[str]]:
    values, names = defaults.derived_params(robot_model(desc, friction), paper.to_dict())
    return paper.with_values(**{k: values[k] for k in names}), list(names)


@cache
def _plant_step_rule(desc: Any, friction: FrictionModel) -> dict:
    return defaults.plant_step_rule(robot_model(desc, friction))


@cache
def _derived_disturbance_scale(desc: Any, friction: FrictionModel) -> tuple[float, ...]:
    return defaults.disturbance_scale(robot_model(desc, friction))


__all__ = ["Scenario", "ScenarioError", "robot_model"]
