"""Plant + controller closed loop as CasADi Functions, in both time semantics (SPEC §7).

The closed-loop state is one column X = [t, q, q̇, φ̂_J, vec(Ŵ1), vec(V̂1), τ_prev, sat] (vec
is column-major, as CasADi stores matrices; τ_prev and sat, the memory of the actuator limits
of SPEC §9, are advanced by the sampled form only and stay 0 in the continuous one). The
runtime parameter vector P stacks the controller's :func:`annsym.layout.param_inputs` in
order, then a disturbance gain (1 = the paper's τ_ed, 0 = none). With a sensing model
(:mod:`annsym.sensing`, sampled form only) X ends with the sensors' state, P with their
runtime values, and the step takes the sample's camera noise.

- continuous: controller states integrated with the plant by classical RK4 of fixed step
  ``dt`` [s] **(choice)**; the projection branches of (25)–(27) act inside the RHS.
- sampled: every Ts the controller step (τ held, zero-order hold) and the exact projection;
  the plant in between by RK4 with ``n_sub`` sub-steps of Ts / n_sub.

:meth:`ClosedLoop.interval` advances X over one logging interval and returns the log row at
its start; :data:`LOG_COLUMNS` names that row.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property
from typing import TYPE_CHECKING

import casadi as ca
import numpy as np

from annsym.controller import ControllerBuilder
from annsym.layout import MEASUREMENT_INPUTS, MEMORY_PORTS, STATE_PORTS, param_inputs
from annsym.robot import RobotModel
from annsym.robots.description import RobotDescription
from annsym.sensing import SensingModel, measure, param_size, sensing_columns, state_size

if TYPE_CHECKING:
    from annsym.scenario import Scenario


def log_columns(n: int, m: int, p: int) -> list[str]:
    """Names of the logged signals, in order (the CSV header of ``trajectory.csv``)."""

    def vec(name: str, k: int) -> list[str]:
        return [f"{name}_{i + 1}" for i in range(k)]

    signals = [("x", m), ("xd", m), ("e1", m), ("q", n), ("qd", n), ("tau", n), ("e2", n), ("phi_hat", p)]
    signals += [("sat", n)]  # 1 where τ was limited (SPEC §9)
    norms = ["e1_norm", "e2_norm", "W_norm", "V_norm", "trace_W", "trace_V"]
    return ["t"] + [c for name, k in signals for c in vec(name, k)] + norms


#: Operations of the forward dynamics up to which an RK4 step inlines them (the PUMA's: 3.4k).
INLINE_DYNAMICS_MAX_OPS = 10_000

#: Largest plant RK4 sub-step between controller samples [s] **(choice)**.
PLANT_STEP = 1e-4


def plant_substeps(sample_period: float, plant_step: float = PLANT_STEP) -> int:
    """Plant RK4 steps per sample: the fewest of at most ``plant_step`` [s] each (inf: one).
    One rule for the Python simulation, the generated C harness, the soak and the firmware."""
    return max(1, math.ceil(sample_period / plant_step - 1e-9))


def plant_step_for(scenario: Scenario, largest: float = PLANT_STEP, friction_scale: float = 1.0) -> float:
    """The plant RK4 step [s] of ``scenario`` (SPEC §7): the smaller of ``largest`` and the
    stiffness bound of its friction (:meth:`annsym.scenario.Scenario.plant_step_rule`:
    h <= c / max_q λ_max(M⁻¹K)), with K times ``friction_scale`` (a study's sample on the
    base's model: λ scales with K). The one place every backend takes its plant step from:
    the Python rollout, the host C plant, the firmware, the study engine, the MuJoCo plant and
    the budget (the PUMA's bound, 0.81 ms, leaves 0.1 ms as it was)."""
    return min(largest, scenario.plant_step_rule()["bound_s"] / max(friction_scale, 1e-300))


def scenario_substeps(scenario: Scenario, sample_period: float, largest: float = PLANT_STEP) -> int:
    """Plant RK4 steps per sample of ``sample_period`` [s] for ``scenario``:
    :func:`plant_substeps` of :func:`plant_step_for`."""
    return plant_substeps(sample_period, plant_step_for(scenario, largest))


@dataclass(frozen=True)
class Timing:
    """Time discretisation of one simulation.

    ``mode``: "continuous" or "sampled"; ``dt`` [s]: the RK4 step (continuous) or the
    controller sample period Ts (sampled); ``n_sub``: plant RK4 sub-steps per sample
    (sampled only); ``steps_per_log``: steps (continuous) or samples (sampled) per log row.
    """

    mode: str
    dt: float
    n_sub: int = 1
    steps_per_log: int = 1

    def __post_init__(self) -> None:
        if self.mode not in ("continuous", "sampled"):
            raise ValueError(f"mode must be 'continuous' or 'sampled', got {self.mode!r}")
        if not (self.dt > 0 and np.isfinite(self.dt)):
            raise ValueError(f"time step must be > 0 s, got {self.dt}")
        if self.n_sub < 1 or self.steps_per_log < 1:
            raise ValueError("n_sub and steps_per_log must be >= 1")

    @property
    def log_period(self) -> float:
        return self.dt * self.steps_per_log


class ClosedLoop:
    """Closed-loop Functions for ``robot`` under ``builder``'s controller.

    ``trajectory(t) -> xd, xd_dot, xd_ddot``; ``disturbance(t) -> tau_ed``.
    """

    def __init__(
        self,
        robot: RobotModel,
        builder: ControllerBuilder,
        trajectory: ca.Function,
        disturbance: ca.Function,
        timing: Timing,
        sensing: SensingModel | None = None,
    ) -> None:
        self.robot, self.builder, self.timing = robot, builder, timing
        # --- sensing (annsym.sensing): only when an effect is on, so the paper's loop is unchanged
        self.sensing = sensing if sensing is not None and sensing.active else None
        if self.sensing is not None and timing.mode != "sampled":
            raise ValueError("sensing: the sensing model needs the sampled form (mode 'sampled')")
        self.trajectory, self.disturbance = trajectory, disturbance
        sz = builder.sizes
        self.sizes = sz
        self.state_shapes = {port.name: port.shape(sz) for port in STATE_PORTS}
        self.memory_shapes = {port.name: port.shape(sz) for port in MEMORY_PORTS}
        self.param_sizes = {port.name: port.numel(sz) for port in param_inputs(sz)}
        n = sz["n"]
        shapes = (self.state_shapes | self.memory_shapes).values()
        self.nx = 1 + 2 * n + sum(r * c for r, c in shapes)
        self.np = sum(self.param_sizes.values()) + 1
        self.columns = log_columns(n, sz["m"], sz["p"])
        self.n_sense_x = state_size(self.sensing, n) if self.sensing else 0
        self.n_sense_p = param_size(self.sensing, n) if self.sensing else 0
        self.nx += self.n_sense_x
        self.np += self.n_sense_p
        if self.sensing:
            self.columns += sensing_columns(n, sz["m"])

    @classmethod
    def layout_only(cls, desc: RobotDescription, n_hidden: int, sensing: SensingModel | None = None) -> ClosedLoop:
        """A ClosedLoop good for packing and unpacking only (builds no Function)."""
        robot = RobotModel(desc)
        builder = ControllerBuilder(robot, n_hidden)
        return cls(robot, builder, None, None, Timing("sampled", 1.0), sensing)  # type: ignore[arg-type]

    # --- packing ------------------------------------------------------------------------
    def pack_state(
        self, t: float, q: np.ndarray, qd: np.ndarray, adaptive: dict[str, np.ndarray], sensors: np.ndarray = ()
    ) -> np.ndarray:
        """X from time [s], joints [rad], rates [rad/s], the adaptive state matrices, the memory
        of the limits (``tau_prev``, ``sat``: from ``adaptive`` where given, else 0) and the
        sensing state (:func:`annsym.sensing.initial_state`; empty without sensing)."""
        parts = [np.array([t]), np.ravel(q), np.ravel(qd)]
        parts += [np.ravel(np.asarray(adaptive[k]), order="F") for k in self.state_shapes]
        parts += [np.ravel(adaptive.get(k, np.zeros(r * c))) for k, (r, c) in self.memory_shapes.items()]
        return np.concatenate([*parts, np.ravel(np.asarray(sensors, dtype=float))])

    def unpack_state(self, X: np.ndarray | ca.SX) -> dict:
        """Inverse of :meth:`pack_state` (numeric arrays or symbols)."""
        n = self.sizes["n"]
        out = {"t": X[0], "q": X[1 : 1 + n], "qd": X[1 + n : 1 + 2 * n]}
        k = 1 + 2 * n
        for name, (r, c) in (self.state_shapes | self.memory_shapes).items():
            block = X[k : k + r * c]
            out[name] = (
                ca.reshape(block, r, c) if isinstance(X, ca.SX | ca.MX) else np.reshape(block, (r, c), order="F")
            )
            k += r * c
        if self.n_sense_x:
            out["sensors"] = X[k : k + self.n_sense_x]
        return out

    def pack_params(
        self, vectors: dict[str, np.ndarray], disturbance_gain: float = 1.0, sensing: np.ndarray = ()
    ) -> np.ndarray:
        """P from the runtime parameter vectors (``ControllerParams.runtime_vectors``) and the
        sensing values (:meth:`annsym.sensing.SensingModel.runtime_vector`; empty without)."""
        parts = [np.ravel(vectors[k]) for k in self.param_sizes] + [[disturbance_gain]]
        return np.concatenate([*parts, np.ravel(np.asarray(sensing, dtype=float))])

    def _unpack_params(self, P: ca.SX) -> tuple[dict[str, ca.SX], ca.SX]:
        out, k = {}, 0
        for name, size in self.param_sizes.items():
            out[name] = P[k : k + size]
            k += size
        return out, P[k]

    # --- building blocks ----------------------------------------------------------------
    def _measure(self, t: ca.SX, q: ca.SX, qd: ca.SX) -> dict[str, ca.SX]:
        xd, xd_dot, xd_ddot = self.trajectory(t)
        x = self.robot.fk(q, self.robot.phi_true)  # ideal camera: true kinematics
        values = {"q": q, "qd": qd, "x": x, "xd": xd, "xd_dot": xd_dot, "xd_ddot": xd_ddot}
        return {port.name: values[port.name] for port in MEASUREMENT_INPUTS}

    def _plant_rate(self, t: ca.SX, q: ca.SX, qd: ca.SX, tau: ca.SX, dist_gain: ca.SX) -> ca.SX:
        tau_ed = dist_gain * self.disturbance(t)
        return ca.vertcat(qd, self.robot.forward_dynamics(q, qd, tau, tau_ed))

    @cached_property
    def continuous_rhs(self) -> ca.Function:
        """``closed_loop_rhs(X, P) -> Xdot, tau, e2, sat``: plant (4) with τ of (18) limited to
        ±τ_max and laws (25)–(27) (the memory of the sampled form is constant)."""
        X, P = ca.SX.sym("X", self.nx), ca.SX.sym("P", self.np)
        s = self.unpack_state(X)
        par, dist_gain = self._unpack_params(P)
        meas = self._measure(s["t"], s["q"], s["qd"])
        state = {k: s[k] for k in self.state_shapes}
        r = self.builder.adaptation_rhs(**meas, **state, **par)
        plant = self._plant_rate(s["t"], s["q"], s["qd"], r["tau"], dist_gain)
        memory = ca.SX.zeros(sum(rows * cols for rows, cols in self.memory_shapes.values()))
        Xdot = ca.vertcat(1, plant, r["phi_hat_dot"], ca.vec(r["W_dot"]), ca.vec(r["V_dot"]), memory)
        outs = [Xdot, r["tau"], r["e2"], r["sat"]]
        return ca.Function("closed_loop_rhs", [X, P], outs, ["X", "P"], ["Xdot", "tau", "e2", "sat"])

    @property
    def plant_sym(self) -> type:
        """The symbol type of an RK4 step of the plant. Small dynamics are inlined four times
        (SX); past INLINE_DYNAMICS_MAX_OPS the step calls them (MX): one inlined RK4 step of a
        7-joint arm is ~115k operations, 2.4 MB of C that gcc needs ~55 s to compile at -O2
        (superlinear in a function's size), against 0.6 MB and 8 s with four calls."""
        return ca.SX if self.robot.forward_dynamics.n_instructions() <= INLINE_DYNAMICS_MAX_OPS else ca.MX

    @cached_property
    def plant_step(self) -> ca.Function:
        """``plant_step(t, q, qd, tau, gain, h) -> q_next, qd_next``: one RK4 step of h [s]
        of the plant (4) with τ held and τ_ed(t) scaled by ``gain``."""
        n = self.sizes["n"]
        sym = self.plant_sym
        t, h, g = sym.sym("t"), sym.sym("h"), sym.sym("gain")
        q, qd, tau = sym.sym("q", n), sym.sym("qd", n), sym.sym("tau", n)
        y = ca.vertcat(q, qd)

        def f(tt: ca.SX, yy: ca.SX) -> ca.SX:
            return self._plant_rate(tt, yy[:n], yy[n:], tau, g)

        y_next = rk4(f, t, y, h)
        return ca.Function(
            "plant_step",
            [t, q, qd, tau, g, h],
            [y_next[:n], y_next[n:]],
            ["t", "q", "qd", "tau", "gain", "h"],
            ["q_next", "qd_next"],
        )

    def _step_continuous(self, X: ca.MX, P: ca.MX) -> tuple[ca.MX, ca.MX, ca.MX, ca.MX]:
        h = self.timing.dt
        rhs = self.continuous_rhs
        k1, tau, e2, sat = rhs(X, P)
        k2 = rhs(X + h / 2 * k1, P)[0]
        k3 = rhs(X + h / 2 * k2, P)[0]
        k4 = rhs(X + h * k3, P)[0]
        return X + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4), tau, e2, sat

    def _step_sampled(self, X: ca.MX, P: ca.MX, noise: ca.MX | None = None) -> tuple[ca.MX, ...]:
        Ts, n_sub = self.timing.dt, self.timing.n_sub
        s = self.unpack_state(X)
        par, dist_gain = self._unpack_params(P)
        meas = self._measure(s["t"], s["q"], s["qd"])
        state = {k: s[k] for k in self.state_shapes | self.memory_shapes}
        if self.sensing:
            meas, sensors_next, sensed = self._sense(meas, s, P, noise)
        out = self.builder.controller_step(**meas, **state, **par, Ts=Ts)
        tau = out["tau"]
        if self.sensing:
            n = self.sizes["n"]
            # the delay: the plant holds the previous sample's τ while this one is computed
            tau = s["sensors"][-n:] if self.sensing.delay else tau
            sensors_next += [out["tau"]] if self.sensing.delay else []
        h = Ts / n_sub
        q, qd = s["q"], s["qd"]
        for k in range(n_sub):
            q, qd = self.plant_step(s["t"] + k * h, q, qd, tau, dist_gain, h)
        X_next = ca.vertcat(s["t"] + Ts, q, qd, out["phi_hat_next"], ca.vec(out["W_next"]), ca.vec(out["V_next"]))
        X_next = ca.vertcat(X_next, out["tau_prev_next"], out["sat_next"])
        if self.sensing:
            outs = (ca.vertcat(X_next, *sensors_next), tau, out["e2"], out["sat_next"])
            return (*outs, ca.vertcat(sensed, out["tau"]))
        return X_next, tau, out["e2"], out["sat_next"]

    def _sense(self, meas: dict, s: dict, P: ca.MX, noise: ca.MX | None) -> tuple[dict, list, ca.MX]:
        """The measurements the controller reads (:func:`annsym.sensing.measure`), the sensors'
        next filter state and the logged measured signals [q_m, q̇_m, x_m]."""
        sensors = s.get("sensors", ca.MX(0, 1))
        values = P[self.np - self.n_sense_p :]
        read, nxt = measure(self.sensing, meas["q"], meas["qd"], meas["x"], sensors, values, noise)
        return meas | read, [nxt[k] for k in ("q_prev", "v") if k in nxt], ca.vertcat(read["q"], read["qd"], read["x"])

    @cached_property
    def step(self) -> ca.Function:
        """``closed_loop_step(X, P) -> X_next, tau, e2, sat``: one RK4 step (continuous) or one
        sample (sampled); τ, e2 and the flags of the limits at its start (τ is held over a
        sample)."""
        X, P = ca.MX.sym("X", self.nx), ca.MX.sym("P", self.np)
        if self.sensing:  # inputs + the sample's camera noise, outputs + the measured signals
            noise = ca.MX.sym("noise", self.sizes["m"]) if self.sensing.noise else None
            ins = [X, P] + ([noise] if noise is not None else [])
            names = ["X", "P"] + (["noise"] if noise is not None else [])
            outs = self._step_sampled(X, P, noise)
            return ca.Function("closed_loop_step", ins, list(outs), names, ["X_next", "tau", "e2", "sat", "sensed"])
        stepper = self._step_continuous if self.timing.mode == "continuous" else self._step_sampled
        outs = stepper(X, P)
        return ca.Function("closed_loop_step", [X, P], list(outs), ["X", "P"], ["X_next", "tau", "e2", "sat"])

    @cached_property
    def log_row(self) -> ca.Function:
        """``log_row(X, P, tau, e2, sat) -> row``: the signals of :func:`log_columns` at X, with
        the weighted traces Tr(Ŵ1Γ_w1⁻¹Ŵ1ᵀ), Tr(V̂1Γ_v1⁻¹V̂1ᵀ) of (29) by the controller's own
        trace stages. MX: the traces and norms stay calls and loops (unrolled over Ŵ1 and V̂1
        they were a fifth of the compiled rollout's code, for one row every few samples)."""
        n = self.sizes["n"]
        X, P = ca.MX.sym("X", self.nx), ca.MX.sym("P", self.np)
        tau, e2, sat = ca.MX.sym("tau", n), ca.MX.sym("e2", n), ca.MX.sym("sat", n)
        # with sensing: the measured signals and the computed τ, appended (sensing_columns)
        sensed = ca.MX.sym("sensed", 3 * n + self.sizes["m"]) if self.sensing else ca.MX(0, 1)
        s = self.unpack_state(X)
        par, _ = self._unpack_params(P)
        meas = self._measure(s["t"], s["q"], s["qd"])
        e1 = meas["x"] - meas["xd"]
        W, V = s["W"], s["V"]
        stages = self.builder.stages
        row = ca.vertcat(
            s["t"],
            meas["x"],
            meas["xd"],
            e1,
            s["q"],
            s["qd"],
            tau,
            e2,
            s["phi_hat"],
            sat,
            ca.norm_2(e1),
            ca.norm_2(e2),
            ca.norm_fro(W),
            ca.norm_fro(V),
            stages["ctl_trace_W"](W, par["gamma_w"]),
            stages["ctl_trace_V"](V, par["gamma_v"]),
        )
        if self.sensing:
            return ca.Function("log_row", [X, P, tau, e2, sat, sensed], [ca.vertcat(row, sensed)])
        return ca.Function("log_row", [X, P, tau, e2, sat], [row], ["X", "P", "tau", "e2", "sat"], ["row"])

    @cached_property
    def interval(self) -> ca.Function:
        """``closed_loop_interval(X, P) -> X_next, row``: ``steps_per_log`` steps, and the
        log row at the interval's start."""
        X, P = ca.MX.sym("X", self.nx), ca.MX.sym("P", self.np)
        k = self.timing.steps_per_log
        if self.sensing and self.sensing.noise:  # one column of camera noise per sample
            noise = ca.MX.sym("noise", self.sizes["m"], k)
            return self._interval_with_noise(X, P, noise)
        out = self.step(X, P)
        row = self.log_row(X, P, *out[1:])
        X_next = out[0]
        if k > 1:
            # mapaccum returns every intermediate state; the interval ends at the last one.
            advance = ca.Function("advance", [X, P], [self.step(X, P)[0]]).mapaccum(k - 1)
            X_next = advance(X_next, P)[:, -1]
        return ca.Function("closed_loop_interval", [X, P], [X_next, row], ["X", "P"], ["X_next", "row"])

    def _interval_with_noise(self, X: ca.MX, P: ca.MX, noise: ca.MX) -> ca.Function:
        """:attr:`interval` when the step takes the camera noise: ``noise`` (m, steps_per_log)."""
        k = self.timing.steps_per_log
        out = self.step(X, P, noise[:, 0])
        row = self.log_row(X, P, *out[1:])
        X_next = out[0]
        if k > 1:
            nz = ca.MX.sym("nz", self.sizes["m"])
            advance = ca.Function("advance", [X, P, nz], [self.step(X, P, nz)[0]]).mapaccum(k - 1)
            X_next = advance(X_next, P, noise[:, 1:])[:, -1]
        return ca.Function("closed_loop_interval", [X, P, noise], [X_next, row], ["X", "P", "noise"], ["X_next", "row"])

    def rollout(self, n_intervals: int) -> ca.Function:
        """``closed_loop_rollout(X0, P) -> X_end, rows``: ``n_intervals`` logging intervals
        in one Function (``mapaccum``); ``rows`` has one column per interval."""
        X, P = ca.MX.sym("X", self.nx), ca.MX.sym("P", self.np)
        if self.sensing and self.sensing.noise:  # rollout(X0, P, noise (m, n_intervals·steps_per_log))
            noise = ca.MX.sym("noise", self.sizes["m"], n_intervals * self.timing.steps_per_log)
            states, rows = self.interval.mapaccum(n_intervals)(X, P, noise)
            outs = [states[:, -1], rows]
            return ca.Function("closed_loop_rollout", [X, P, noise], outs, ["X", "P", "noise"], ["X_end", "rows"])
        states, rows = self.interval.mapaccum(n_intervals)(X, P)
        return ca.Function("closed_loop_rollout", [X, P], [states[:, -1], rows], ["X", "P"], ["X_end", "rows"])


def rk4(f, t, y, h):  # noqa: ANN001, ANN201 (casadi expressions)
    """One classical Runge–Kutta step of ẏ = f(t, y) with step h."""
    k1 = f(t, y)
    k2 = f(t + h / 2, y + h / 2 * k1)
    k3 = f(t + h / 2, y + h / 2 * k2)
    k4 = f(t + h, y + h * k3)
    return y + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
