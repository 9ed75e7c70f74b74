"""A general serial chain, the form in which URDF arms are described (SPEC §8).

The chain runs from a base link to a tip link through joints of type revolute, continuous
(a revolute joint without limits), prismatic or fixed. Joint k carries its child link k
relative to its parent link by

    A_k(q) = [R(rpy_k), t_k] · Rot(a_k, q)        (revolute, continuous)
    A_k(q) = [R(rpy_k), t_k] · Trans(q · a_k)     (prismatic)
    A_k    = [R(rpy_k), t_k]                      (fixed)

with the origin translation t_k [m] (each component a number or the *name* of an uncertain
parameter of φ_J), the origin rotation R(rpy_k) = Rz(yaw) Ry(pitch) Rx(roll) (URDF
convention, known) and the unit axis a_k (known). The tip position is the origin of the
last child link; it is linear in every translation component (SPEC §8).

``links[k]`` is the rigid body that rides on child link k, in that link's frame: the
link's own inertial plus everything attached to it off the chain (locked joints, fixed
bodies), merged by :func:`merge_inertias`. Units as in :mod:`annsym.robots.description`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from annsym.robots.common import Length, check_common, check_joints_move_inertia, check_vector
from annsym.robots.description import JointDrive, LinkInertia

#: joint types of a chain (continuous = revolute without limits)
JOINT_TYPES = ("revolute", "continuous", "prismatic", "fixed")
#: joint types that move (one joint coordinate each)
ACTUATED_TYPES = ("revolute", "continuous", "prismatic")
#: how far an axis may be from unit length (URDF decimals are normalised by the loader)
AXIS_UNIT_ABS = 1e-9
#: entries of a constant rotation this close to 0 or ±1 are snapped there, so that e.g.
#: cos(π/2) = 6e-17 becomes a structural zero of the symbolic model (smaller expressions,
#: and components along a joint axis stay exactly constant).
ROTATION_SNAP_ABS = 1e-15
#: coordinate names of the translation components
AXES = ("x", "y", "z")


def snap(values: np.ndarray) -> np.ndarray:
    """``values`` with entries within ROTATION_SNAP_ABS of 0, ±1 replaced by 0, ±1."""
    out = np.array(values, dtype=float)
    for target in (0.0, 1.0, -1.0):
        out[np.abs(out - target) < ROTATION_SNAP_ABS] = target
    return out + 0.0  # no negative zeros


def rpy_matrix(rpy: tuple[float, float, float]) -> np.ndarray:
    """R(rpy) = Rz(yaw) Ry(pitch) Rx(roll) (3×3), the URDF origin rotation, snapped."""
    r, p, y = rpy
    cr, sr, cp, sp, cy, sy = math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), math.sin(y)
    Rx = np.array([[1.0, 0.0, 0.0], [0.0, cr, -sr], [0.0, sr, cr]])
    Ry = np.array([[cp, 0.0, sp], [0.0, 1.0, 0.0], [-sp, 0.0, cp]])
    Rz = np.array([[cy, -sy, 0.0], [sy, cy, 0.0], [0.0, 0.0, 1.0]])
    return snap(Rz @ Ry @ Rx)


@dataclass(frozen=True)
class ChainJoint:
    """One joint of a serial chain: origin (``xyz`` [m], ``rpy`` [rad]), ``axis``, ``type``.

    ``xyz`` entries are numbers [m] or names of uncertain parameters; ``axis`` is a unit
    vector in the joint frame (ignored for fixed joints).
    """

    name: str
    type: str
    xyz: tuple[Length, Length, Length] = (0.0, 0.0, 0.0)
    rpy: tuple[float, float, float] = (0.0, 0.0, 0.0)
    axis: tuple[float, float, float] = (0.0, 0.0, 1.0)

    def __post_init__(self) -> None:
        owner = f"ChainJoint {self.name!r}"
        if not self.name:
            raise ValueError("ChainJoint.name must not be empty")
        if self.type not in JOINT_TYPES:
            raise ValueError(f"{owner}: type must be one of {JOINT_TYPES}, got {self.type!r}")
        if len(self.xyz) != 3:
            raise ValueError(f"{owner}: xyz must have 3 entries, got {len(self.xyz)}")
        for value in self.xyz:
            if isinstance(value, str):
                if not value:
                    raise ValueError(f"{owner}: xyz: a parameter name must not be empty")
            else:
                check_vector(owner, "xyz", (value,), 1)
        check_vector(owner, "rpy", self.rpy, 3)
        check_vector(owner, "axis", self.axis, 3)
        if self.actuated and abs(math.sqrt(sum(a * a for a in self.axis)) - 1.0) > AXIS_UNIT_ABS:
            raise ValueError(f"{owner}: axis must be a unit vector, got {self.axis}")

    @property
    def actuated(self) -> bool:
        """True for a joint that moves (revolute, continuous, prismatic)."""
        return self.type in ACTUATED_TYPES

    @property
    def revolute(self) -> bool:
        """True for a joint that turns (revolute, continuous)."""
        return self.type in ("revolute", "continuous")

    @property
    def rotation(self) -> np.ndarray:
        """R(rpy) (3×3) of the origin, snapped (:func:`rpy_matrix`)."""
        return rpy_matrix(self.rpy)


@dataclass(frozen=True)
class ChainDescription:
    """A serial arm given by its chain of joints (SPEC §8), the counterpart of the DH form.

    ``joints`` run from the base link to the tip link (fixed ones included, also after the
    last actuated joint); ``links[k]`` rides on the child link of ``joints[k]`` (same
    length). ``drives``, ``joint_ranges``, ``effort_limits`` [N m or N] and
    ``velocity_limits`` [rad/s or m/s] have one entry per actuated joint in chain order
    (limits: empty tuple when unknown). ``base_link``/``tip_link`` name the end links
    (informative). The task-space vector is the tip position on ``task_axes`` of the base
    frame; gravity [m/s²] is given in the base frame.
    """

    name: str
    joints: tuple[ChainJoint, ...]
    links: tuple[LinkInertia, ...]
    drives: tuple[JointDrive, ...]
    phi_names: tuple[str, ...]
    phi_true: tuple[float, ...]
    phi_lo: tuple[float, ...]
    phi_hi: tuple[float, ...]
    phi0: tuple[float, ...]
    task_axes: tuple[int, ...] = (0, 1, 2)
    gravity: tuple[float, float, float] = (0.0, 0.0, -9.81)
    joint_ranges: tuple[tuple[float, float], ...] = field(default=())
    effort_limits: tuple[float, ...] = ()
    velocity_limits: tuple[float, ...] = ()
    base_link: str = ""
    tip_link: str = ""
    reference: str = ""
    #: why ``task_axes`` are what they are when the loader chose them (a planar chain), else ""
    task_axes_rule: str = ""

    def __post_init__(self) -> None:
        if not self.joints:
            raise ValueError(f"{self.name}: joints must not be empty")
        if len(self.links) != len(self.joints):
            raise ValueError(f"{self.name}: links must have one LinkInertia per joint ({len(self.joints)})")
        names = [j.name for j in self.joints]
        if len(set(names)) != len(names):
            raise ValueError(f"{self.name}: joint names must be distinct, got {names}")
        if self.n == 0:
            raise ValueError(f"{self.name}: joints: the chain has no actuated joint")
        if len(self.drives) != self.n:
            raise ValueError(f"{self.name}: drives must have one JointDrive per actuated joint ({self.n})")
        used = {x for j in self.joints for x in j.xyz if isinstance(x, str)}
        check_common(self, used)
        at = [k for k, j in enumerate(self.joints) if j.actuated]
        check_joints_move_inertia(
            self.name,
            self.joint_names,
            [self.joints[k].type == "prismatic" for k in at],
            [self.links[k:] for k in at],
            [d.reflected_inertia for d in self.drives],
        )

    @property
    def actuated_joints(self) -> tuple[ChainJoint, ...]:
        """The joints that move, base to tip."""
        return tuple(j for j in self.joints if j.actuated)

    @property
    def joint_names(self) -> tuple[str, ...]:
        """Names of the actuated joints, base to tip."""
        return tuple(j.name for j in self.actuated_joints)

    @property
    def n(self) -> int:
        """Number of actuated joints n."""
        return len(self.actuated_joints)

    @property
    def m(self) -> int:
        """Task-space dimension m."""
        return len(self.task_axes)

    @property
    def p(self) -> int:
        """Number of uncertain kinematic parameters p."""
        return len(self.phi_names)


def merge_inertias(parts: list[tuple[float, np.ndarray, np.ndarray]]) -> tuple[float, np.ndarray, np.ndarray]:
    """One rigid body from several, all in one frame: (mass [kg], com (3) [m], tensor (3×3) [kg m²]).

    Each part is (mass, centre of mass, inertia tensor about its own centre of mass); the
    result's tensor is about the common centre of mass (parallel-axis theorem,
    I = Σ I_k + m_k (|d_k|² E − d_k d_kᵀ), d_k = c_k − c). Massless parts add their tensor
    only; a massless result has its centre of mass at the origin.
    """
    mass = float(sum(m for m, _, _ in parts))
    com = sum((m * np.asarray(c, dtype=float) for m, c, _ in parts), np.zeros(3))
    com = com / mass if mass > 0 else np.zeros(3)
    tensor = np.zeros((3, 3))
    for m, c, inertia in parts:
        d = np.asarray(c, dtype=float) - com
        tensor += np.asarray(inertia, dtype=float) + m * (d @ d * np.eye(3) - np.outer(d, d))
    return mass, com, tensor
