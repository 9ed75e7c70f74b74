"""Desired task-space trajectories and the external disturbance (Section 5, SPEC §2–3).

Each trajectory is a ``casadi.Function`` ``name(t) -> xd, xd_dot, xd_ddot`` (m each, [m],
[m/s], [m/s²]) with analytic derivatives obtained by differentiating x_d(t) symbolically.
"""

from __future__ import annotations

import casadi as ca

from annsym.dynamics import paper_disturbance_expr


def _from_position(name: str, t: ca.SX, xd: ca.SX) -> ca.Function:
    v = ca.jacobian(xd, t)
    a = ca.jacobian(v, t)
    return ca.Function(name, [t], [xd, v, a], ["t"], ["xd", "xd_dot", "xd_ddot"])


def straight_line() -> ca.Function:
    """The paper's line x_d(t) = (0.01t + 0.4021, 0.03t − 0.2001, 0.02t + 0.3818) [m]."""
    t = ca.SX.sym("t")
    xd = ca.vertcat(0.01 * t + 0.4021, 0.03 * t - 0.2001, 0.02 * t + 0.3818)
    return _from_position("line", t, xd)


def back_and_forth_line(period: float = 20.0) -> ca.Function:
    """The paper's line driven back and forth forever: the path parameter follows a smooth
    triangle s(t) = (period/4)(1 − cos(2πt/period)) ∈ [0, period/2] [s], so the arm covers
    the first ``period/2`` seconds of the paper's line and returns, with ẋ_d continuous."""
    t = ca.SX.sym("t")
    s = period / 4 * (1 - ca.cos(2 * ca.pi * t / period))
    xd = ca.vertcat(0.01 * s + 0.4021, 0.03 * s - 0.2001, 0.02 * s + 0.3818)
    return _from_position("line_back_and_forth", t, xd)


def circle(
    radius: float = 0.05, period: float = 10.0, centre: tuple[float, float, float] = (0.4521, -0.15005, 0.3818)
) -> ca.Function:
    """A horizontal circle of ``radius`` [m] and ``period`` [s] around ``centre`` [m],
    starting at the point nearest +x."""
    t = ca.SX.sym("t")
    w = 2 * ca.pi / period
    xd = ca.vertcat(centre[0] + radius * ca.cos(w * t), centre[1] + radius * ca.sin(w * t), centre[2])
    return _from_position("circle", t, xd)


TRAJECTORIES = {"line": straight_line, "line-back-and-forth": back_and_forth_line, "circle": circle}


def paper_disturbance() -> ca.Function:
    """``disturbance(t) -> tau_ed[3]`` [N m] of Section 5."""
    t = ca.SX.sym("t")
    return ca.Function("disturbance", [t], [paper_disturbance_expr(t)], ["t"], ["tau_ed"])
