"""Forward kinematics, Jacobian and kinematic regressor of a serial arm (eqs. 2–3).

All builders are pure CasADi (SX). The uncertain lengths φ_J enter the link transforms as
symbols, so that h(q, φ_J) is linear in φ_J and the regressor Y_J = ∂(J v)/∂φ_J is exact
(Property 1, eq. 3).

The builders are generic over the robot descriptions (a DH table, or a chain of URDF-style
joints, SPEC §8). What differs is the geometry, reached through three generic functions
registered per description type (:func:`functools.singledispatch`):

- :func:`link_frames` — base-to-body transforms; the last one's origin is the tip,
- :func:`angular_jacobians` — each body's angular-velocity Jacobian (3×n),
- :func:`moving_bodies` — the rigid bodies that the joints move, for the dynamics.

A new description type registers these three; nothing else changes.
"""

from __future__ import annotations

from functools import singledispatch
from typing import NamedTuple

import casadi as ca
import numpy as np

from annsym.robots.chain import ChainDescription, ChainJoint
from annsym.robots.common import ArmDescription, Length
from annsym.robots.description import RobotDescription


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


class Body(NamedTuple):
    """One rigid body moved by the joints, as the dynamics needs it.

    ``T`` (4×4) base-to-body transform; ``Jw`` (3×n) its angular-velocity Jacobian;
    ``mass`` [kg]; ``com`` (3) [m] centre of mass and ``inertia`` (3×3) [kg m²] tensor about
    it, both in the body frame (DM, or SX when they depend on a symbolic φ).
    """

    T: ca.SX
    Jw: ca.SX
    mass: float
    com: ca.DM | ca.SX
    inertia: ca.DM | ca.SX


@singledispatch
def link_frames(desc: ArmDescription, q: ca.SX, phi: ca.SX) -> list[ca.SX]:
    """Base-to-link transforms (4×4), base to tip; the last one's origin is the tip [m].

    q: (n,) joint coordinates [rad or m]; phi: (p,) kinematic parameters [m].
    """
    raise TypeError(f"no kinematics registered for {type(desc).__name__}")


@singledispatch
def angular_jacobians(desc: ArmDescription, frames: list[ca.SX]) -> list[ca.SX | None]:
    """Angular-velocity Jacobian (3×n) of each frame of :func:`link_frames` (None: static)."""
    raise TypeError(f"no kinematics registered for {type(desc).__name__}")


@singledispatch
def moving_bodies(desc: ArmDescription, q: ca.SX, phi: ca.SX | ca.DM) -> list[Body]:
    """The rigid bodies that the joints move (static ones left out), for M(q) and P(q)."""
    raise TypeError(f"no kinematics registered for {type(desc).__name__}")


def has_kinematics(desc: object) -> bool:
    """True when the three generic functions above are registered for the type of ``desc``."""
    return all(
        f.dispatch(type(desc)) is not f.dispatch(object) for f in (link_frames, angular_jacobians, moving_bodies)
    )


# --- Denavit–Hartenberg table ------------------------------------------------------------
@link_frames.register
def _dh_link_frames(desc: RobotDescription, q: ca.SX, phi: ca.SX) -> list[ca.SX]:
    """T_0i for i = 1..len(dh); locked joints sit at q = 0; a prismatic q_i adds to d_i."""
    phi_by_name = {name: phi[k] for k, name in enumerate(desc.phi_names)}
    frames = []
    T = ca.SX.eye(4)
    for i, row in enumerate(desc.dh):
        qi = q[i] if i < desc.n_actuated else 0.0
        if row.prismatic:
            A = dh_transform(row.theta_offset, qi + row.d, _length(row.a, phi_by_name), row.alpha)
        else:
            A = dh_transform(
                qi + row.theta_offset,
                _length(row.d, phi_by_name),
                _length(row.a, phi_by_name),
                row.alpha,
            )
        T = ca.mtimes(T, A)
        frames.append(T)
    return frames


@angular_jacobians.register
def _dh_angular_jacobians(desc: RobotDescription, frames: list[ca.SX]) -> list[ca.SX | None]:
    """Joint i turns about z_{i-1} (zero column if prismatic); link i moves with joints <= i."""
    n = desc.n
    z_axes = [ca.DM([0, 0, 1])] + [T[0:3, 2] for T in frames[: n - 1]]
    columns = [ca.SX.zeros(3, 1) if row.prismatic else z for row, z in zip(desc.dh, z_axes, strict=False)]
    result = []
    for i in range(len(frames)):
        n_moving = min(i + 1, n)  # locked links past the actuated ones move with all n joints
        result.append(ca.horzcat(*columns[:n_moving], ca.SX.zeros(3, n - n_moving)))
    return result


@moving_bodies.register
def _dh_moving_bodies(desc: RobotDescription, q: ca.SX, phi: ca.SX | ca.DM) -> list[Body]:
    """One body per DH row, each link's own data (locked links ride on the last actuated)."""
    frames = link_frames(desc, q, phi)
    return [
        Body(T, Jw, link.mass, ca.DM(link.com), ca.DM(link.tensor))
        for T, Jw, link in zip(frames, angular_jacobians(desc, frames), desc.links, strict=True)
    ]


# --- serial chain of URDF-style joints (SPEC §8) -----------------------------------------
def axis_rotation(axis: tuple[float, float, float], angle: ca.SX) -> ca.SX:
    """Rot(a, θ) (3×3) about the unit ``axis``: c E + s [a]× + (1 − c) a aᵀ (Rodrigues).

    About ±x, ±y, ±z the elementary rotation is written out, so that the entries are exactly
    c, ±s, 0 and 1 (no 1 − (1 − c) terms).
    """
    c, s = ca.cos(angle), ca.sin(angle)
    a = np.asarray(axis, dtype=float)
    (nonzero,) = np.nonzero(a)
    if len(nonzero) == 1 and abs(a[nonzero[0]]) == 1.0:
        k = int(nonzero[0])
        i, j = (k + 1) % 3, (k + 2) % 3
        sign = float(a[k])
        rows: list[list[ca.SX | float]] = [[0.0] * 3 for _ in range(3)]
        rows[k][k] = 1.0
        rows[i][i], rows[j][j] = c, c
        rows[i][j], rows[j][i] = -sign * s, sign * s
        return ca.vertcat(*[ca.horzcat(*r) for r in rows])
    skew = np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])
    return c * ca.DM.eye(3) + s * ca.DM(skew) + (1 - c) * ca.DM(np.outer(a, a))


def _translation(joint: ChainJoint, phi_by_name: dict[str, ca.SX]) -> ca.SX:
    return ca.vertcat(*[_length(x, phi_by_name) for x in joint.xyz])


def _frame(R: ca.SX, p: ca.SX) -> ca.SX:
    return ca.vertcat(ca.horzcat(R, p), ca.DM([[0, 0, 0, 1]]))


def _chain_poses(desc: ChainDescription, q: ca.SX, phi: ca.SX | ca.DM) -> list[tuple[ca.SX, ca.SX]]:
    """(R, p) of every child link: R_k = R_{k-1} R(rpy_k) Rot(a_k, q), p_k = p_{k-1} + R_{k-1} t_k
    (+ R_k a_k q for a prismatic joint)."""
    phi_by_name = {name: phi[k] for k, name in enumerate(desc.phi_names)}
    R, p = ca.SX.eye(3), ca.SX.zeros(3, 1)
    poses = []
    i = 0
    for joint in desc.joints:
        p = p + ca.mtimes(R, _translation(joint, phi_by_name))
        R0 = ca.DM(joint.rotation)
        if joint.revolute:
            R = ca.mtimes(R, ca.mtimes(R0, axis_rotation(joint.axis, q[i])))
        else:
            R = ca.mtimes(R, R0)
        if joint.type == "prismatic":
            p = p + ca.mtimes(R, ca.DM(joint.axis)) * q[i]
        i += joint.actuated
        poses.append((R, p))
    return poses


@link_frames.register
def _chain_link_frames(desc: ChainDescription, q: ca.SX, phi: ca.SX) -> list[ca.SX]:
    """Base-to-child-link transform of every joint of the chain, base to tip."""
    return [_frame(R, p) for R, p in _chain_poses(desc, q, phi)]


@angular_jacobians.register
def _chain_angular_jacobians(desc: ChainDescription, frames: list[ca.SX]) -> list[ca.SX | None]:
    """Column j: the world axis R_j a_j of revolute joint j (zero for prismatic), for the
    joints at or before the body; None for bodies before the first actuated joint."""
    n = desc.n
    columns: list[ca.SX] = []
    result: list[ca.SX | None] = []
    for joint, T in zip(desc.joints, frames, strict=True):
        if joint.actuated:
            # Rot(a, q) a = a: the child frame maps the joint-frame axis to the world axis.
            columns.append(ca.mtimes(T[0:3, 0:3], ca.DM(joint.axis)) if joint.revolute else ca.SX.zeros(3, 1))
        result.append(ca.horzcat(*columns, ca.SX.zeros(3, n - len(columns))) if columns else None)
    return result


def lumped_links(desc: ChainDescription, phi: ca.SX | ca.DM) -> list[tuple[int, float, ca.SX, ca.SX]]:
    """The chain's links merged per actuated joint (fixed joints carry no motion).

    One entry (k, mass [kg], com (3) [m], tensor (3×3) [kg m²]) per actuated joint that
    carries mass or inertia, k its index in ``desc.joints``: the child link of joint k plus
    the child links of the fixed joints up to the next actuated one, all in the frame of
    child link k (parallel-axis theorem). Casadi arithmetic, so that a symbolic φ (fixed-joint offsets may be
    uncertain) stays exact; with a numeric φ it folds to numbers.
    """
    phi_by_name = {name: phi[k] for k, name in enumerate(desc.phi_names)}
    groups: list[tuple[int, list[tuple[float, ca.SX, ca.SX]]]] = []
    R_rel, p_rel = ca.DM.eye(3), ca.DM.zeros(3, 1)
    for k, (joint, link) in enumerate(zip(desc.joints, desc.links, strict=True)):
        if joint.actuated:
            R_rel, p_rel = ca.DM.eye(3), ca.DM.zeros(3, 1)
            groups.append((k, []))
        elif not groups:
            continue  # before the first actuated joint: static
        else:
            p_rel = p_rel + ca.mtimes(R_rel, _translation(joint, phi_by_name))
            R_rel = ca.mtimes(R_rel, ca.DM(joint.rotation))
        if link.mass == 0 and not np.any(link.tensor):
            continue
        com = p_rel + ca.mtimes(R_rel, ca.DM(link.com))
        groups[-1][1].append((link.mass, com, ca.mtimes([R_rel, ca.DM(link.tensor), R_rel.T])))
    lumped = []
    for k, parts in groups:
        if not parts:
            continue  # nothing with mass or inertia rides on this joint
        mass = float(sum(m for m, _, _ in parts))
        com = sum((m * c for m, c, _ in parts), ca.DM.zeros(3, 1)) / mass if mass > 0 else ca.DM.zeros(3, 1)
        tensor = ca.DM.zeros(3, 3)
        for m, c, inertia in parts:
            d = c - com
            tensor = tensor + inertia + m * (ca.dot(d, d) * ca.DM.eye(3) - ca.mtimes(d, d.T))
        lumped.append((k, mass, com, tensor))
    return lumped


@moving_bodies.register
def _chain_moving_bodies(desc: ChainDescription, q: ca.SX, phi: ca.SX | ca.DM) -> list[Body]:
    """One body per actuated joint: its child link with the fixed bodies after it merged."""
    frames = link_frames(desc, q, phi)
    jacobians = angular_jacobians(desc, frames)
    return [Body(frames[k], jacobians[k], mass, com, tensor) for k, mass, com, tensor in lumped_links(desc, phi)]


# --- generic builders ----------------------------------------------------------------------
def end_effector_position(desc: ArmDescription, q: ca.SX, phi: ca.SX) -> ca.SX:
    """Task-space position x = h(q, φ_J) ∈ R^m [m]: last frame's origin on ``task_axes``."""
    origin = link_frames(desc, q, phi)[-1][0:3, 3]
    return ca.vertcat(*[origin[k] for k in desc.task_axes])


def symbols(desc: ArmDescription) -> dict[str, ca.SX]:
    """Fresh SX symbols q, v (n) and phi (p) for building the kinematic Functions."""
    return {
        "q": ca.SX.sym("q", desc.n),
        "v": ca.SX.sym("v", desc.n),
        "phi": ca.SX.sym("phi", desc.p),
    }


def build_fk(desc: ArmDescription) -> ca.Function:
    """``fk(q[n], phi[p]) -> x[m]``: forward kinematics h(q, φ_J) [m] (tip on ``task_axes``)."""
    s = symbols(desc)
    x = end_effector_position(desc, s["q"], s["phi"])
    return ca.Function("fk", [s["q"], s["phi"]], [x], ["q", "phi"], ["x"])


def build_jacobian(desc: ArmDescription) -> ca.Function:
    """``jacobian(q[n], phi[p]) -> J[m×n]``: J = ∂h/∂q by algorithmic differentiation (2)."""
    s = symbols(desc)
    x = end_effector_position(desc, s["q"], s["phi"])
    J = ca.jacobian(x, s["q"])
    return ca.Function("jacobian", [s["q"], s["phi"]], [J], ["q", "phi"], ["J"])


def build_regressor(desc: ArmDescription) -> ca.Function:
    """``regressor(q[n], v[n]) -> Y[m×p]`` with J(q, φ) v = Y(q, v) φ (Property 1, eq. 3).

    Y = ∂(J v)/∂φ. Because h is linear in φ, Y does not depend on φ; it is still derived
    with φ symbolic, and the Function is built only after checking that independence. (With
    a prismatic joint, or a length that is not uncertain, h is affine in φ: then
    J(q, φ) v = Y φ + J(q, 0) v, and differences J(q, φ̂) v − J(q, φ) v = Y (φ̂ − φ) exactly.)
    """
    s = symbols(desc)
    x = end_effector_position(desc, s["q"], s["phi"])
    Jv = ca.mtimes(ca.jacobian(x, s["q"]), s["v"])
    Y = ca.jacobian(Jv, s["phi"])
    if ca.depends_on(Y, s["phi"]):
        raise ValueError(f"{desc.name}: J v is not linear in phi; Property 1 does not hold")
    return ca.Function("regressor", [s["q"], s["v"]], [Y], ["q", "v"], ["Y"])
