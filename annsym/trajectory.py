"""Desired task-space trajectories and the external disturbance (Section 5, SPEC §2–3).

A trajectory is a frozen, validated description (:class:`Line`, :class:`BackAndForthLine`,
:class:`Circle`); its :meth:`function` is a ``casadi.Function`` ``name(t) -> xd, xd_dot,
xd_ddot`` (m each, [m], [m/s], [m/s²]) with analytic derivatives obtained by differentiating
x_d(t) symbolically. Being data, a trajectory is part of a :class:`annsym.scenario.Scenario`
and of the cache keys of what is compiled from it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import casadi as ca

from annsym.dynamics import paper_disturbance_expr


def _from_position(name: str, t: ca.SX, xd: ca.SX) -> ca.Function:
    v = ca.jacobian(xd, t)
    a = ca.jacobian(v, t)
    return ca.Function(name, [t], [xd, v, a], ["t"], ["xd", "xd_dot", "xd_ddot"])


def _finite_tuple(label: str, values: tuple[float, ...]) -> tuple[float, ...]:
    out = tuple(float(v) for v in values)
    if not out or not all(math.isfinite(v) for v in out):
        raise ValueError(f"{label}: must be a non-empty vector of finite numbers, got {values!r}")
    return out


def _positive(label: str, value: float) -> float:
    if not (isinstance(value, int | float) and math.isfinite(value) and value > 0):
        raise ValueError(f"{label}: must be a finite number > 0, got {value!r}")
    return float(value)


@dataclass(frozen=True)
class Line:
    """x_d(t) = ``start`` + ``velocity``·t [m], m = len(start) task axes."""

    start: tuple[float, ...]
    velocity: tuple[float, ...]

    name = "line"

    def __post_init__(self) -> None:
        object.__setattr__(self, "start", _finite_tuple("trajectory start", self.start))
        object.__setattr__(self, "velocity", _finite_tuple("trajectory velocity", self.velocity))
        if len(self.start) != len(self.velocity):
            raise ValueError("trajectory: start and velocity need the same number of axes")

    @property
    def m(self) -> int:
        return len(self.start)

    def position(self, s: ca.SX) -> ca.SX:
        """x_d at path time ``s`` [s], axis by axis v·s + x0 (v·s − |x0| for x0 < 0: the same
        value, written as the paper writes it)."""
        return ca.vertcat(
            *[v * s + x0 if x0 >= 0 else v * s - (-x0) for x0, v in zip(self.start, self.velocity, strict=True)]
        )

    def function(self) -> ca.Function:
        t = ca.SX.sym("t")
        return _from_position(self.name, t, self.position(t))


@dataclass(frozen=True)
class BackAndForthLine(Line):
    """A :class:`Line` driven back and forth forever: the path time follows a smooth triangle
    s(t) = (period/4)(1 − cos(2πt/period)) ∈ [0, period/2] [s], so the arm covers the first
    ``period/2`` seconds of the line and returns, with ẋ_d continuous."""

    period: float = 20.0

    name = "line_back_and_forth"

    def __post_init__(self) -> None:
        super().__post_init__()
        object.__setattr__(self, "period", _positive("trajectory period", self.period))

    def function(self) -> ca.Function:
        t = ca.SX.sym("t")
        s = self.period / 4 * (1 - ca.cos(2 * ca.pi * t / self.period))
        return _from_position(self.name, t, self.position(s))


@dataclass(frozen=True)
class Circle:
    """A circle of ``radius`` [m] and ``period`` [s] around ``centre`` [m] in the plane of
    task axes ``plane`` (indices into x_d), starting at the point nearest +plane[0]."""

    centre: tuple[float, ...]
    radius: float
    period: float
    plane: tuple[int, int] = (0, 1)

    name = "circle"

    def __post_init__(self) -> None:
        object.__setattr__(self, "centre", _finite_tuple("trajectory centre", self.centre))
        object.__setattr__(self, "radius", _positive("trajectory radius", self.radius))
        object.__setattr__(self, "period", _positive("trajectory period", self.period))
        a, b = self.plane
        if a == b or not (0 <= a < self.m and 0 <= b < self.m):
            raise ValueError(f"trajectory plane: two distinct axes of the {self.m} task axes, got {self.plane}")

    @property
    def m(self) -> int:
        return len(self.centre)

    def function(self) -> ca.Function:
        t = ca.SX.sym("t")
        w = 2 * ca.pi / self.period
        a, b = self.plane
        axes = []
        for k, c in enumerate(self.centre):
            if k == a:
                axes.append(c + self.radius * ca.cos(w * t))
            elif k == b:
                axes.append(c + self.radius * ca.sin(w * t))
            else:
                axes.append(c)
        return _from_position(self.name, t, ca.vertcat(*axes))


Trajectory = Line | BackAndForthLine | Circle

#: The paper's line of Section 5, x_d(t) = (0.01t + 0.4021, 0.03t − 0.2001, 0.02t + 0.3818) [m].
PAPER_LINE = Line(start=(0.4021, -0.2001, 0.3818), velocity=(0.01, 0.03, 0.02))


def straight_line() -> ca.Function:
    """The paper's line as a Function (:data:`PAPER_LINE`)."""
    return PAPER_LINE.function()


def paper_disturbance() -> ca.Function:
    """``disturbance(t) -> tau_ed[3]`` [N m] of Section 5."""
    return disturbance_function(3)


def disturbance_function(n: int, scale: tuple[float, ...] | None = None) -> ca.Function:
    """``disturbance(t) -> tau_ed[n]`` [N m]: the paper's waveforms of Section 5, joint i taking
    component i mod 3, times ``scale[i]`` (None: 1 for every joint, the paper's τ_ed for n = 3).
    The scenario's disturbance gain multiplies it at run time."""
    t = ca.SX.sym("t")
    base = paper_disturbance_expr(t)
    if n == 3 and scale is None:
        tau = base
    else:
        scale = scale if scale is not None else (1.0,) * n
        if len(scale) != n:
            raise ValueError(f"disturbance scale: needs {n} entries, got {len(scale)}")
        tau = ca.vertcat(*[float(scale[i]) * base[i % 3] for i in range(n)])
    return ca.Function("disturbance", [t], [tau], ["t"], ["tau_ed"])
