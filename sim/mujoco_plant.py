"""The sampled controller against MuJoCo: an independent plant for the closed loop (SPEC §7).

Every sample period T_s the registry's ``controller_step`` (the very Function the symbolic
sampled loop and the generated C evaluate) reads the joints q, q̇ from MuJoCo's ``qpos``,
``qvel`` and the tip position x from MuJoCo's tip site (:data:`sim.mujoco_model.TIP_SITE`: the
camera of the paper sees MuJoCo's arm, not our forward kinematics), computes τ and its next
adaptive state. τ is held while MuJoCo integrates the plant over ``n_sub`` RK4 steps of
T_s / n_sub — the sub-step of the symbolic sampled loop — with the generalised force
``qfrc_applied = τ − gain · τ_ed(t)``, τ_ed the scenario's disturbance (eq. 4 has τ_ed on the left).
As the symbolic RK4 evaluates τ_ed at each of its stages, so does this plant: MuJoCo's control
callback runs at every RK4 stage with the stage's time, and sets ``qfrc_applied`` there (held
over a whole step instead, at its midpoint, τ_ed alone made the two plants differ by 3e-9 m in
e1 over 2 s of the Panda; with it they agree to rounding).

The log has the columns of :func:`annsym.closed_loop.log_columns` at the same times as the
symbolic run (the registry's ``log_row`` of the state read from MuJoCo); x and e1 are the values
the controller measured (MuJoCo's site).
"""

from __future__ import annotations

import sys
import time
from collections.abc import Iterator
from contextlib import contextmanager

import casadi as ca
import numpy as np

from annsym.closed_loop import ClosedLoop
from annsym.layout import MEMORY_PORTS, STATE_PORTS
from annsym.registry import registry
from annsym.robots.common import inertia_note
from annsym.scenario import Scenario
from codegen.progress import progress
from sim.compiled import compiled
from sim.mujoco_model import TIP_SITE, MujocoModel, import_mujoco, mujoco_model
from sim.simulate import (
    SimulationConfig,
    SimulationDivergedError,
    SimulationError,
    SimulationResult,
    check_log_size,
    pack_params,
)

#: simulated time between progress updates [s]
PROGRESS_STEP_S = 0.1
#: the controller's adaptive state and the memory of its actuator limits (SPEC §9): input
#: ``name``, output ``name_next`` of ``controller_step``
ADAPTIVE = tuple(port.name for port in STATE_PORTS + MEMORY_PORTS)


class BufferedFunction:
    """A ``casadi.Function`` evaluated in place on numpy buffers (``Function.buffer``): ``args``
    and ``res`` map the input and output names to flat arrays (column-major, as CasADi stores
    matrices), so a call converts nothing. Dense inputs and outputs only."""

    def __init__(self, function: ca.Function) -> None:
        for i in range(function.n_out()):
            if not function.sparsity_out(i).is_dense():
                raise ValueError(f"{function.name()}: output {function.name_out(i)} is not dense")
        self._buffer, self._eval = function.buffer()
        self.args = {name: np.zeros(function.numel_in(i)) for i, name in enumerate(function.name_in())}
        self.res = {name: np.zeros(function.numel_out(i)) for i, name in enumerate(function.name_out())}
        for i, value in enumerate(self.args.values()):
            self._buffer.set_arg(i, memoryview(value))
        for i, value in enumerate(self.res.values()):
            self._buffer.set_res(i, memoryview(value))

    def __call__(self) -> None:
        self._eval()


def controller_function(scenario: Scenario, *, quiet: bool = False) -> tuple:
    """The registry's ``controller_step`` of ``scenario``, compiled and cached; (function, was_cached).

    The step is built from the robot's kinematics and N_h alone (the plant's friction, the
    trajectory and the disturbance are not part of it: measurements and x_d are inputs), so
    only those key the cache: the friction variants of a robot share one compiled step."""
    structure = scenario.structure()
    spec = {key: structure[key] for key in ("robot", "robot_digest", "N_h")} | {"variant": "speed"}
    return compiled("controller_step", spec, lambda: registry(scenario).controller["controller_step"], quiet=quiet)


#: where MuJoCo's RK4 evaluates the forces within a step of h: its stage times s + c h
RK4_STAGES = (0.0, 0.5, 0.5, 1.0)


class _Plant:
    """The MuJoCo side of one run: model, data, the tip site, the applied forces and MuJoCo's
    warnings. ``disturbance`` is the scenario's ``disturbance(t) -> tau_ed`` [N m]; ``steps``
    the RK4 steps per sample of ``timestep`` [s] each."""

    def __init__(self, scenario: Scenario, timestep: float, steps: int, disturbance: ca.Function) -> None:
        self.mujoco = import_mujoco()
        self.built = mujoco_model(scenario.robot, scenario.friction, timestep)
        self.model = self.built.compile()
        self.data = self.mujoco.MjData(self.model)
        self.tip = self.model.site(TIP_SITE).id
        self.axes = list(scenario.robot.task_axes)
        self.warnings: list[str] = []
        self.steps, self.gain = steps, scenario.disturbance_gain
        #: offsets of the stage times within one sample [s], in the order MuJoCo visits them
        self.offsets = ((np.arange(steps)[:, None] + np.array(RK4_STAGES)) * timestep).ravel()
        self.disturbance = BufferedFunction(disturbance.map(self.offsets.size))
        self.stage_t = np.zeros(self.offsets.size)
        self.forces = np.zeros((self.offsets.size, scenario.robot.n))  # one row per stage [N m]
        self.stage = 0

    @contextmanager
    def running(self) -> Iterator[None]:
        """Within: the control callback applies τ − τ_ed(t) at every RK4 stage, and MuJoCo's
        warnings (a diverging plant) are collected, not printed — the divergence is reported
        once, with the first of them. Both are MuJoCo's global hooks: restored on the way out."""
        mujoco = self.mujoco
        previous = mujoco.get_mju_user_warning(), mujoco.get_mjcb_control()
        mujoco.set_mju_user_warning(self.warnings.append)
        mujoco.set_mjcb_control(self._control)
        try:
            yield
        finally:
            mujoco.set_mju_user_warning(previous[0])
            mujoco.set_mjcb_control(previous[1])

    def _control(self, model: object, data: object) -> None:
        """MuJoCo's control callback, called at each RK4 stage (``data.time`` its time): the
        stage's force, computed for the whole sample by :meth:`advance`."""
        k = self.stage
        if abs(data.time - self.stage_t[k]) > 1e-9 * (1.0 + abs(self.stage_t[k])):  # type: ignore[attr-defined]
            raise RuntimeError(f"MuJoCo's RK4 stage at t = {data.time!r} s, expected {self.stage_t[k]!r} s")  # type: ignore[attr-defined]
        data.qfrc_applied[:] = self.forces[k]  # type: ignore[attr-defined]
        self.stage = k + 1

    def measure(self, q: np.ndarray, qd: np.ndarray, x: np.ndarray) -> None:
        """Write q, q̇ [rad, rad/s] and the tip position x [m] (task axes) into the arrays."""
        self.mujoco.mj_kinematics(self.model, self.data)
        q[:], qd[:], x[:] = self.data.qpos, self.data.qvel, self.data.site_xpos[self.tip][self.axes]

    def advance(self, t: float, tau: np.ndarray) -> None:
        """One sample from time ``t`` [s]: ``steps`` RK4 steps with τ [N m] held and τ_ed(t) at
        every stage's time, as the symbolic plant's RK4 has it."""
        self.stage_t[:] = t + self.offsets
        self.forces[:] = tau
        if self.gain != 0.0:
            self.disturbance.args["t"][:] = self.stage_t
            self.disturbance()
            self.forces -= self.gain * self.disturbance.res["tau_ed"].reshape(self.forces.shape)
        self.stage = 0
        self.data.time = t  # the sample's time, as the symbolic loop accumulates it
        for _ in range(self.steps):
            self.mujoco.mj_step(self.model, self.data)


def simulate_mujoco(
    scenario: Scenario | None = None, config: SimulationConfig | None = None, *, quiet: bool = False
) -> SimulationResult:
    """Run the sampled controller of ``scenario`` (None: the paper's Section 5) against a MuJoCo
    model of its robot (:func:`sim.mujoco_model.mujoco_model`) as ``config`` says (mode
    "sampled" only; None: sampled, 10 s).

    Returns a :class:`sim.simulate.SimulationResult` with the same rows as
    :func:`sim.simulate.simulate` (SI units) and ``extra`` naming the plant. Raises
    :class:`SimulationError` for another mode, ``ImportError`` (with the install command) without
    the ``mujoco`` package, :class:`SimulationDivergedError` (partial result) when a signal
    becomes non-finite."""
    scenario = scenario if scenario is not None else Scenario()
    config = config or SimulationConfig(mode="sampled")
    if config.mode != "sampled":
        raise SimulationError(f"mode: the MuJoCo plant runs the sampled controller only, got {config.mode!r}")
    check_log_size(scenario, config)
    note = inertia_note(scenario.robot)
    if note and not quiet:
        print(f"annsym: note: {note}; the MuJoCo model takes it as given", file=sys.stderr)
    started = time.perf_counter()
    timing = config.timing(scenario)
    Ts, n_sub, per_log = timing.dt, timing.n_sub, timing.steps_per_log
    n_rows = max(1, round(config.duration / timing.log_period)) + 1  # rows at 0, Δ, ..., T
    n_samples = (n_rows - 1) * per_log + 1
    reg = registry(scenario)
    plant = _Plant(scenario, Ts / n_sub, n_sub, reg.plant["disturbance"])
    ctl, cached = controller_function(scenario, quiet=quiet)
    loop = reg.closed_loop(timing)
    layout = ClosedLoop.layout_only(scenario.robot, scenario.n_hidden)
    # the sample times accumulate T_s as the symbolic loop's state does
    t = np.cumsum(np.r_[0.0, np.full(n_samples - 1, Ts)])
    xd, xd_dot, xd_ddot = (np.array(v) for v in reg.reference["trajectory"].map(n_samples)(t[None, :]))

    ctl_io, row_io = BufferedFunction(ctl), BufferedFunction(loop.log_row)
    a, r = ctl_io.args, ctl_io.res
    for name, value in (scenario.runtime_vectors() | {"Ts": Ts}).items():
        a[name][:] = np.ravel(value)
    x0 = scenario.initial_state()
    for name in ADAPTIVE:
        a[name][:] = np.ravel(x0[name], order="F") if name in x0 else 0.0  # the memory starts at 0
    plant.data.qpos[:], plant.data.qvel[:] = x0["q"], x0["qd"]
    row_io.args["P"][:] = pack_params(scenario)
    columns = loop.columns
    m = scenario.robot.m
    x_col, e1_col = (slice(columns.index(f"{s}_1"), columns.index(f"{s}_1") + m) for s in ("x", "e1"))
    rows: list[np.ndarray] = []
    diverged = None
    report_every = max(1, round(PROGRESS_STEP_S / Ts))
    with progress(config.duration, "simulating (MuJoCo plant)", "s", quiet=quiet) as bar, plant.running():
        for k in range(n_samples):
            plant.measure(a["q"], a["qd"], a["x"])
            a["xd"][:], a["xd_dot"][:], a["xd_ddot"][:] = xd[:, k], xd_dot[:, k], xd_ddot[:, k]
            ctl_io()
            if k % per_log == 0:
                row_io.args["X"][:] = layout.pack_state(t[k], a["q"], a["qd"], {n: a[n] for n in ADAPTIVE})
                row_io.args["tau"][:], row_io.args["e2"][:], row_io.args["sat"][:] = r["tau"], r["e2"], r["sat_next"]
                row_io()
                row = row_io.res["row"].copy()
                # x and e1 as the controller measured them: MuJoCo's tip site
                row[x_col], row[e1_col], row[columns.index("e1_norm")] = a["x"], r["e1"], np.linalg.norm(r["e1"])
                if not np.all(np.isfinite(row)):
                    bad = columns[int(np.argmax(~np.isfinite(row)))]
                    why = f" (MuJoCo: {plant.warnings[0].strip()})" if plant.warnings else ""
                    diverged = f"simulation diverged at t = {t[k]:.4f} s: {bad} is not finite{why}"
                    break
                rows.append(row)
            if k == n_samples - 1:
                break
            for name in ADAPTIVE:
                a[name][:] = r[f"{name}_next"]
            plant.advance(t[k], r["tau"])
            if (k + 1) % report_every == 0:
                bar.update(min(report_every * Ts, config.duration - bar.n))
    final_state = {}
    if diverged is None:
        state = {n: a[n] for n in ADAPTIVE}
        final_state = layout.unpack_state(layout.pack_state(t[-1], plant.data.qpos, plant.data.qvel, state))
    result = SimulationResult(
        columns,
        np.vstack(rows) if rows else np.empty((0, len(columns))),
        config,
        scenario,
        timing,
        time.perf_counter() - started,
        cached,
        diverged=diverged,
        final_state=final_state,
        extra=plant_facts(plant.built, Ts / n_sub),
    )
    if diverged:
        raise SimulationDivergedError(diverged, result)
    return result


def plant_facts(built: MujocoModel, timestep: float) -> dict:
    """What ``summary.json`` says about the MuJoCo plant: its version, step [s] and joint terms."""
    mujoco = import_mujoco()
    terms = built.terms
    return {
        "plant": "mujoco",
        "mujoco_version": mujoco.__version__,
        "mujoco_timestep_s": timestep,
        "mujoco_armature": [t.armature for t in terms],
        "mujoco_damping": [t.damping for t in terms],
        "mujoco_frictionloss": [t.frictionloss for t in terms],
        "mujoco_coulomb_offset_left_out": [t.coulomb_offset for t in terms],
    }
