"""Forward kinematics, Jacobian and kinematic regressor from a DH table (eqs. 2–3).

All builders are pure CasADi (SX). The uncertain lengths φ_J enter the DH transforms as
symbols, so that h(q, φ_J) is linear in φ_J and the regressor Y_J = ∂(J v)/∂φ_J is exact
(Property 1, eq. 3).
"""

from __future__ import annotations

import casadi as ca

from annsym.robots.description import Length, RobotDescription


def dh_transform(theta: ca.SX, d: ca.SX, a: ca.SX, alpha: float) -> ca.SX:
    """Homogeneous transform ``Rz(θ) Tz(d) Tx(a) Rx(α)`` (4×4) of one standard DH row."""
    ct, st = ca.cos(theta), ca.sin(theta)
    ca_, sa = ca.cos(alpha), ca.sin(alpha)
    # Round cos/sin of the constant twist so that ±π/2 gives exact 0 and ±1.
    ca_, sa = round(float(ca_), 15), round(float(sa), 15)
    return ca.vertcat(
        ca.horzcat(ct, -st * ca_, st * sa, a * ct),
        ca.horzcat(st, ct * ca_, -ct * sa, a * st),
        ca.horzcat(0, sa, ca_, d),
        ca.horzcat(0, 0, 0, 1),
    )


def _length(value: Length, phi_by_name: dict[str, ca.SX]) -> ca.SX | float:
    return phi_by_name[value] if isinstance(value, str) else float(value)


def link_frames(desc: RobotDescription, q: ca.SX, phi: ca.SX) -> list[ca.SX]:
    """Base-to-link transforms T_0i (4×4) for i = 1..len(dh); locked joints sit at q = 0.

    q: (n,) actuated joint angles [rad]; phi: (p,) kinematic parameters [m].
    """
    phi_by_name = {name: phi[k] for k, name in enumerate(desc.phi_names)}
    frames = []
    T = ca.SX.eye(4)
    for i, row in enumerate(desc.dh):
        qi = q[i] if i < desc.n_actuated else 0.0
        A = dh_transform(
            qi + row.theta_offset,
            _length(row.d, phi_by_name),
            _length(row.a, phi_by_name),
            row.alpha,
        )
        T = ca.mtimes(T, A)
        frames.append(T)
    return frames


def end_effector_position(desc: RobotDescription, q: ca.SX, phi: ca.SX) -> ca.SX:
    """Task-space position x = h(q, φ_J) ∈ R^m [m]: last frame's origin on ``task_axes``."""
    origin = link_frames(desc, q, phi)[-1][0:3, 3]
    return ca.vertcat(*[origin[k] for k in desc.task_axes])


def symbols(desc: RobotDescription) -> dict[str, ca.SX]:
    """Fresh SX symbols q, v (n) and phi (p) for building the kinematic Functions."""
    return {
        "q": ca.SX.sym("q", desc.n),
        "v": ca.SX.sym("v", desc.n),
        "phi": ca.SX.sym("phi", desc.p),
    }


def build_fk(desc: RobotDescription) -> ca.Function:
    """``fk(q[n], phi[p]) -> x[m]``: forward kinematics h(q, φ_J) [m]."""
    s = symbols(desc)
    x = end_effector_position(desc, s["q"], s["phi"])
    return ca.Function("fk", [s["q"], s["phi"]], [x], ["q", "phi"], ["x"])


def build_jacobian(desc: RobotDescription) -> ca.Function:
    """``jacobian(q[n], phi[p]) -> J[m×n]``: J = ∂h/∂q by algorithmic differentiation (2)."""
    s = symbols(desc)
    x = end_effector_position(desc, s["q"], s["phi"])
    J = ca.jacobian(x, s["q"])
    return ca.Function("jacobian", [s["q"], s["phi"]], [J], ["q", "phi"], ["J"])


def build_regressor(desc: RobotDescription) -> ca.Function:
    """``regressor(q[n], v[n]) -> Y[m×p]`` with J(q, φ) v = Y(q, v) φ (Property 1, eq. 3).

    Y = ∂(J v)/∂φ. Because h is linear in φ, Y does not depend on φ; it is still derived
    with φ symbolic, and the Function is built only after checking that independence.
    """
    s = symbols(desc)
    x = end_effector_position(desc, s["q"], s["phi"])
    Jv = ca.mtimes(ca.jacobian(x, s["q"]), s["v"])
    Y = ca.jacobian(Jv, s["phi"])
    if ca.depends_on(Y, s["phi"]):
        raise ValueError(f"{desc.name}: J v is not linear in phi; Property 1 does not hold")
    return ca.Function("regressor", [s["q"], s["v"]], [Y], ["q", "v"], ["Y"])
