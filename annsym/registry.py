"""The one list of exported Functions: codegen, the simulation and the tests read it here.

``registry(scenario, variant)`` returns, for the scenario's robot, N_h, trajectory and
disturbance (:class:`annsym.scenario.Scenario`; default the paper's), every Function by name,
grouped:

- ``controller`` — the sampled step ``controller_step`` (SPEC §7) that the simulation
  evaluates;
- ``stages`` — the stage Functions the generated ``annsym_step`` calls as CasADi C
  (``ctl_kinematics`` and ``ctl_finish`` of :class:`annsym.controller.ControllerBuilder`,
  SX for both variants);
- ``kernels`` — the kernels of the loops ``annsym_step`` runs for the rest of the step
  (a = V̂1 Z̄1, the pass over Ŵ1's columns, the weighted traces, the rank-one updates in
  place): :attr:`~annsym.controller.ControllerBuilder.entry_kernels` and
  :attr:`~annsym.controller.ControllerBuilder.column_kernels`;
- ``plant`` — host-side testing only: ``plant_step`` (RK4 of eq. 4) and ``disturbance``;
- ``reference`` — the scenario's desired trajectory ``trajectory(t) -> xd, xd_dot, xd_ddot``;
- ``model`` — the symbolic robot and controller pieces, exported for checking.

``variant`` "speed" builds ``controller_step`` from scalar SX stages, "size" from matrix MX
stages (``mapaccum`` and ``map`` over columns); both come from the same code in
:mod:`annsym.controller` and export the same stages and kernels (the generated C differs in
how its loops are written: unrolled and blocked for "speed", compact for "size").
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca

from annsym.closed_loop import ClosedLoop, Timing
from annsym.controller import ControllerBuilder
from annsym.robot import RobotModel
from annsym.scenario import Scenario
from annsym.sensing import SensingModel
from annsym.trajectory import disturbance_function

VARIANTS = ("speed", "size")

#: per variant, the stages exported as CasADi C; the passes over V̂1 and Ŵ1 (a = V̂1 Z̄1, the
#: pass over Ŵ1's columns, the traces, the rank-one updates) are loops of the kernels in C
#: for both: their unrolled SX reloads every operand (a store may alias any input), a loop
#: keeps Z̄1, the sums and the coefficients in registers.
EXPORTED_STAGES: dict[str, tuple[str, ...]] = {
    "speed": ("ctl_kinematics", "ctl_finish"),
    "size": ("ctl_kinematics", "ctl_finish"),
}


@dataclass(frozen=True)
class Registry:
    """Exported Functions by group; ``sizes`` are the structural sizes they were built with."""

    controller: dict[str, ca.Function]
    stages: dict[str, ca.Function]
    kernels: dict[str, ca.Function]
    plant: dict[str, ca.Function]
    reference: dict[str, ca.Function]
    model: dict[str, ca.Function]
    sizes: dict[str, int]
    robot: RobotModel
    #: the scalar (SX) builder of the controller Functions of the closed loops
    builder: ControllerBuilder

    def all(self) -> dict[str, ca.Function]:
        return self.controller | self.plant | self.model

    def closed_loop(self, timing: Timing, sensing: SensingModel | None = None) -> ClosedLoop:
        """The closed loop of these Functions (plant, controller, trajectory, disturbance) with
        ``timing`` and, optionally, a sensing model: what the simulation rolls out and the
        firmware's plant side is cut from."""
        reference, disturbance = self.reference["trajectory"], self.plant["disturbance"]
        return ClosedLoop(self.robot, self.builder, reference, disturbance, timing, sensing)


def registry(scenario: Scenario | None = None, variant: str = "speed") -> Registry:
    """The registry of ``scenario`` (None: the paper's) for ``variant`` ("speed" or "size").

    Built once per distinct structure (robot, friction, N_h, trajectory, disturbance):
    the gains and bounds are runtime inputs of every Function."""
    if variant not in VARIANTS:
        raise ValueError(f"variant must be one of {VARIANTS}, got {variant!r}")
    scenario = scenario if scenario is not None else Scenario()
    # keyed on what the trajectory's Function is (Scenario.trajectory_key), not on the object:
    # a user's trajectory need be neither hashable nor honest in its __eq__
    key = (scenario.model, scenario.n_hidden, scenario.trajectory_key, scenario.disturbance_scale, variant)
    if key not in _REGISTRIES:
        _REGISTRIES[key] = _registry(*key[:2], scenario.trajectory, *key[3:])
    return _REGISTRIES[key]


#: the registries built in this process, by (model, N_h, trajectory key, disturbance scale, variant)
_REGISTRIES: dict[tuple, Registry] = {}


def _registry(
    robot: RobotModel, n_hidden: int, trajectory: object, disturbance_scale: tuple | None, variant: str
) -> Registry:
    sym = ca.SX if variant == "speed" else ca.MX
    builder = ControllerBuilder(robot, n_hidden, sym=sym)
    scalar = builder if variant == "speed" else ControllerBuilder(robot, n_hidden)
    disturbance = disturbance_function(robot.n, disturbance_scale)
    reference = trajectory.function()  # type: ignore[attr-defined]
    loop = ClosedLoop(robot, scalar, reference, disturbance, Timing("sampled", 1e-3))
    stages = builder.stages | {"ctl_finish": builder.stage_finish}
    return Registry(
        controller={"controller_step": builder.controller_step},
        stages={name: stages[name] for name in EXPORTED_STAGES[variant]},
        kernels=builder.entry_kernels | builder.column_kernels,
        plant={"plant_step": loop.plant_step, "disturbance": disturbance},
        reference={"trajectory": reference},
        model={
            "fk": robot.fk,
            "jacobian": robot.jacobian,
            "regressor": robot.regressor,
            "forward_dynamics": robot.forward_dynamics,
            "qd_desired": scalar.qd_desired,
            "robust_term": scalar.robust_term,
            "nn_forward": scalar.nn_forward,
            "control_torque": scalar.control_torque,
            "adaptation_rhs": scalar.adaptation_rhs,
        },
        sizes=dict(builder.sizes),
        robot=robot,
        builder=scalar,
    )
