"""What every robot description offers, and the validation rules they share.

Two description types exist: :class:`annsym.robots.description.RobotDescription` (a
Denavit–Hartenberg table) and :class:`annsym.robots.chain.ChainDescription` (a serial chain of
URDF-style joints, SPEC §8). The symbolic model (:mod:`annsym.kinematics`,
:mod:`annsym.dynamics`, :class:`annsym.robot.RobotModel`) and every consumer of a model read
only the attributes of :class:`ArmDescription`; the geometry behind them is reached through
the generic functions of :mod:`annsym.kinematics`, registered per description type.

Units: metres, radians, kilograms, kg·m², N·m, N·m·s/rad, seconds.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Protocol, runtime_checkable

import numpy as np

#: A length is either a number [m] or the name of an uncertain parameter of φ_J.
Length = float | str

#: Gravity [m/s²] of a loaded robot, in its base frame: 9.81 m/s² along −z.
GRAVITY = (0.0, 0.0, -9.81)

#: Default relative error of the initial estimate of a loaded robot: φ̂(0) = (1 − PHI_ERROR) φ_true.
PHI_ERROR = 0.2
#: Default half-width of the box of a loaded robot, relative: φ_true ± PHI_MARGIN |φ_true|.
PHI_MARGIN = 0.5

#: Relative tolerance of the positive-semidefinite test of an inertia tensor: its smallest
#: eigenvalue may be this far below 0, relative to the largest (rounding of URDF decimals).
INERTIA_PSD_REL = 1e-9


@runtime_checkable
class ArmDescription(Protocol):
    """The common interface of the robot descriptions.

    ``n`` actuated joints, ``m`` task axes, ``p`` uncertain kinematic parameters φ_J with
    true value, box [lo, hi] and initial estimate; ``links`` the rigid bodies (LinkInertia);
    ``drives`` one JointDrive per actuated joint; ``joint_ranges``, ``effort_limits`` [N m or
    N], ``velocity_limits`` [rad/s or m/s] one entry per actuated joint (the limits are empty
    tuples when unknown); ``joint_names`` the actuated joints from base to tip.
    """

    name: str
    phi_names: tuple[str, ...]
    phi_true: tuple[float, ...]
    phi_lo: tuple[float, ...]
    phi_hi: tuple[float, ...]
    phi0: tuple[float, ...]
    task_axes: tuple[int, ...]
    gravity: tuple[float, float, float]
    joint_ranges: tuple[tuple[float, float], ...]
    effort_limits: tuple[float, ...]
    velocity_limits: tuple[float, ...]
    reference: str

    @property
    def n(self) -> int: ...

    @property
    def m(self) -> int: ...

    @property
    def p(self) -> int: ...

    @property
    def joint_names(self) -> tuple[str, ...]: ...

    @property
    def drives(self) -> tuple: ...

    @property
    def links(self) -> tuple: ...


class RobotFileError(ValueError):
    """A robot source (built-in name, data file, URDF) that cannot be loaded; one line,
    naming the file and the key (or joint/link) at fault."""


def phi_box(
    phi_true: Sequence[float], phi_error: float = PHI_ERROR, phi_margin: float = PHI_MARGIN
) -> tuple[tuple[float, ...], tuple[float, ...], tuple[float, ...]]:
    """Default (phi_lo, phi_hi, phi0) around ``phi_true`` [m]: φ ± phi_margin |φ|, (1 − phi_error) φ.

    Needs 0 <= phi_error <= phi_margin (so that φ̂(0) lies in the box) and φ ≠ 0 (else the
    box is empty).
    """
    if not 0 <= phi_error <= phi_margin:
        raise ValueError(f"need 0 <= phi_error <= phi_margin, got phi_error = {phi_error}, phi_margin = {phi_margin}")
    true = [float(v) for v in phi_true]
    lo = tuple(v - phi_margin * abs(v) for v in true)
    hi = tuple(v + phi_margin * abs(v) for v in true)
    return lo, hi, tuple((1 - phi_error) * v for v in true)


def parse_task_axes(value: str | Sequence[int | str]) -> tuple[int, ...]:
    """Task axes from "xyz"-style letters or indices 0..2, e.g. "xz" or (0, 2) -> (0, 2)."""
    letters = {"x": 0, "y": 1, "z": 2}
    items = list(value.replace(",", "")) if isinstance(value, str) else list(value)
    axes = []
    for item in items:
        if isinstance(item, str) and item.lower() in letters:
            axes.append(letters[item.lower()])
        elif isinstance(item, int) and not isinstance(item, bool) and item in (0, 1, 2):
            axes.append(item)
        else:
            raise ValueError(f"task_axes: {item!r} is not one of x, y, z, 0, 1, 2")
    return tuple(axes)


def check_vector(owner: str, label: str, values: Sequence[float], size: int) -> None:
    """``values`` has ``size`` finite numbers, else ValueError naming ``owner: label``."""
    if len(values) != size:
        raise ValueError(f"{owner}: {label} must have {size} entries, got {len(values)}")
    for v in values:
        if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
            raise ValueError(f"{owner}: {label} entries must be finite numbers, got {v!r}")


def check_mass(owner: str, mass: float) -> None:
    """A link mass [kg] is a finite number >= 0, else ValueError naming ``owner``."""
    if isinstance(mass, bool) or not isinstance(mass, int | float) or not math.isfinite(mass) or mass < 0:
        raise ValueError(f"{owner}: mass must be a finite number >= 0 [kg], got {mass!r}")


def principal_moments(tensor: np.ndarray) -> np.ndarray:
    """The principal moments (3, ascending) [kg m²] of a symmetric 3×3 inertia tensor."""
    return np.linalg.eigvalsh(0.5 * (tensor + tensor.T))


def breaks_triangle_inequality(tensor: np.ndarray) -> bool:
    """True when the principal moments A <= B <= C of ``tensor`` have A + B < C (beyond the
    rounding INERTIA_PSD_REL): no rigid body has such a tensor (C = ∫(x² + y²) dm <=
    ∫(y² + z²) dm + ∫(x² + z²) dm = A + B)."""
    scale = float(np.max(np.abs(tensor)))
    a, b, c = principal_moments(tensor)
    return bool(a + b < c - INERTIA_PSD_REL * scale)


def _written(tensor: np.ndarray) -> str:
    (ixx, ixy, ixz), (_, iyy, iyz), (_, _, izz) = (tuple(float(v) for v in row) for row in tensor)
    return f"ixx={ixx:g} iyy={iyy:g} izz={izz:g} ixy={ixy:g} ixz={ixz:g} iyz={iyz:g}"


def check_inertia_tensor(owner: str, tensor: np.ndarray, published: str = "") -> None:
    """A 3×3 inertia tensor [kg m²] is that of a rigid body: symmetric, positive semidefinite
    (up to rounding) and its principal moments obey the triangle inequality A + B >= C.

    ``published`` names where a data set that breaks the triangle inequality was published
    (Corke's PUMA 560, links 1 and 3): such a tensor is then kept as published (SPEC §2) and
    :func:`inertia_note` says so; without it, it is refused. ValueError naming ``owner`` and
    the tensor's entries.
    """
    tensor = np.asarray(tensor, dtype=float)
    if tensor.shape != (3, 3) or not np.all(np.isfinite(tensor)):
        raise ValueError(f"{owner}: inertia must be a 3×3 tensor of finite numbers, got {tensor.tolist()}")
    scale = float(np.max(np.abs(tensor)))
    if scale == 0.0:
        return
    if np.max(np.abs(tensor - tensor.T)) > INERTIA_PSD_REL * scale:
        raise ValueError(f"{owner}: inertia tensor must be symmetric")
    smallest = float(principal_moments(tensor).min())
    if smallest < -INERTIA_PSD_REL * scale:
        raise ValueError(
            f"{owner}: inertia tensor must be positive semidefinite ({_written(tensor)}: "
            f"smallest principal moment {smallest:.3g} kg m²)"
        )
    if breaks_triangle_inequality(tensor) and not published:
        a, b, c = principal_moments(tensor)
        raise ValueError(
            f"{owner}: inertia ({_written(tensor)}) is no rigid body's: its principal moments "
            f"{a:.4g}, {b:.4g}, {c:.4g} kg m² break the triangle inequality A + B >= C"
        )


def check_drive(
    owner: str, motor_inertia: float, gear_ratio: float, viscous: float, coulomb_pos: float, coulomb_neg: float
) -> None:
    """The drive data of one joint (motor side, SPEC §2): finite numbers, Jm >= 0, G != 0 (the
    motor must drive the joint: τ_link = G τ_motor), B >= 0, Tc+ >= 0 >= Tc−. ValueError
    naming ``owner`` and the value."""
    values = {
        "motor_inertia": motor_inertia,
        "gear_ratio": gear_ratio,
        "viscous": viscous,
        "coulomb_pos": coulomb_pos,
        "coulomb_neg": coulomb_neg,
    }
    for label, v in values.items():
        if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
            raise ValueError(f"{owner}: {label} must be a finite number, got {v!r}")
    for label in ("motor_inertia", "viscous", "coulomb_pos"):
        if values[label] < 0:
            raise ValueError(f"{owner}: {label} must be >= 0, got {values[label]!r}")
    if coulomb_neg > 0:
        raise ValueError(f"{owner}: coulomb_neg must be <= 0, got {coulomb_neg!r}")
    if gear_ratio == 0:
        raise ValueError(f"{owner}: gear_ratio must not be 0 (the motor would not drive the joint)")


def check_phi_box(name: str, phi_names: Sequence[str], lo: Sequence[float], hi: Sequence[float]) -> None:
    """Every uncertain parameter's box [φ⁻, φ⁺] [m] has lo < hi: an empty box (lo > hi) has no
    estimate in it, a point (lo = hi) leaves the update law (25) nothing to adapt. The
    default box φ ± margin·|φ| of a parameter whose true value is 0 is such a point."""
    for k, (pname, a, b) in enumerate(zip(phi_names, lo, hi, strict=True)):
        if not a < b:
            raise ValueError(
                f"{name}: uncertain parameter {pname!r} (phi[{k}]): its box [{a:g}, {b:g}] is empty (needs lo < hi); "
                "a parameter whose true value is 0 gets an empty default box: give it lo and hi (robot data file) "
                "or make another one uncertain"
            )


def check_joints_move_inertia(
    name: str,
    joint_names: Sequence[str],
    prismatic: Sequence[bool],
    outboard: Sequence[Sequence[object]],
    reflected: Sequence[float],
) -> None:
    """M(q) can be positive definite (SPEC Property 2) only if every actuated joint moves
    something: a revolute joint some mass or inertia, a prismatic joint some mass, among the
    links outboard of it (``outboard[i]``, LinkInertia), or its motor's reflected inertia
    Jm G² (``reflected[i]``) is > 0. ValueError naming the first joint that moves nothing."""
    for joint, slides, links, armature in zip(joint_names, prismatic, outboard, reflected, strict=True):
        if armature > 0:
            continue
        moved = any(link.mass > 0 for link in links)  # type: ignore[attr-defined]
        if not slides:
            moved = moved or any(np.any(link.tensor != 0) for link in links)  # type: ignore[attr-defined]
        if not moved:
            what = "mass" if slides else "mass or inertia"
            raise ValueError(
                f"{name}: joint {joint!r} moves no {what} (the links it carries and its motor inertia are all 0): "
                "the mass matrix M(q) must be positive definite (Property 2)"
            )


def inertia_note(desc: ArmDescription) -> str:
    """One line naming the links whose inertia breaks the triangle inequality and is kept as
    published (:func:`check_inertia_tensor`), with the source; "" when there are none."""
    kept = [
        (k + 1, link.published)  # type: ignore[attr-defined]
        for k, link in enumerate(desc.links)
        if link.published and breaks_triangle_inequality(link.tensor)  # type: ignore[attr-defined]
    ]
    if not kept:
        return ""
    links = ", ".join(str(k) for k, _ in kept)
    sources = "; ".join(sorted({source for _, source in kept}))
    return (
        f"the inertia of link(s) {links} of {desc.name} breaks the triangle inequality A + B >= C "
        f"of principal moments (no rigid body has it): kept as published ({sources})"
    )


def check_common(desc: ArmDescription, phi_used: set[str]) -> None:
    """The rules that every description obeys; ValueError naming the offending field.

    ``phi_used`` are the parameter names that the geometry refers to; they must be exactly
    ``phi_names`` (each one used, none missing).
    """
    name, n, p = desc.name, desc.n, len(desc.phi_names)
    if len(set(desc.phi_names)) != p:
        raise ValueError(f"{name}: phi_names must be distinct, got {desc.phi_names}")
    for label in ("phi_true", "phi_lo", "phi_hi", "phi0"):
        if len(getattr(desc, label)) != p:
            raise ValueError(f"{name}: {label} must have {p} entries")
    lo, hi = np.asarray(desc.phi_lo, dtype=float), np.asarray(desc.phi_hi, dtype=float)
    check_phi_box(name, desc.phi_names, desc.phi_lo, desc.phi_hi)
    for label in ("phi_true", "phi0"):
        v = np.asarray(getattr(desc, label), dtype=float)
        if np.any(v < lo) or np.any(v > hi):
            raise ValueError(f"{name}: {label} must lie in [phi_lo, phi_hi]")
    if phi_used != set(desc.phi_names):
        raise ValueError(f"{name}: parameter names used by the geometry {sorted(phi_used)} != phi_names")
    if not set(desc.task_axes) <= {0, 1, 2} or len(set(desc.task_axes)) != len(desc.task_axes):
        raise ValueError(f"{name}: task_axes must be distinct entries of 0, 1, 2")
    if not desc.task_axes:
        raise ValueError(f"{name}: task_axes must name at least one axis")
    if len(desc.task_axes) > n:
        raise ValueError(
            f"{name}: task_axes: m = {len(desc.task_axes)} exceeds the n = {n} actuated joints; "
            "choose at most n task axes (task_axes=, --task-axes, e.g. xz)"
        )
    check_vector(name, "gravity", desc.gravity, 3)
    if desc.joint_ranges:
        if len(desc.joint_ranges) != n:
            raise ValueError(f"{name}: joint_ranges needs one (lo, hi) per actuated joint")
        for k, r in enumerate(desc.joint_ranges):
            check_vector(name, f"joint_ranges[{k}]", r, 2)
            if not r[0] < r[1]:
                raise ValueError(f"{name}: joint_ranges[{k}] must have lo < hi, got {r}")
    for label in ("effort_limits", "velocity_limits"):
        limits = getattr(desc, label)
        if limits:
            check_vector(name, label, limits, n)
            if min(limits) <= 0:
                raise ValueError(f"{name}: {label} must be > 0, got {limits}")
    if len(desc.joint_names) != n or len(set(desc.joint_names)) != n:
        raise ValueError(f"{name}: joint_names must be {n} distinct names, got {desc.joint_names}")
