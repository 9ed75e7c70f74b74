"""Robot descriptions as frozen, validated data: the Denavit–Hartenberg form.

A robot is described by its Denavit–Hartenberg table, the inertial data of each link and
the drive data (motor inertia, gear ratio, friction) of each actuated joint. Lengths that
are *uncertain* (the kinematic parameter vector φ_J of the paper, eq. 2) are given by name
instead of by value; their true values live in ``phi_true``. A new robot is a new data
module that builds one :class:`RobotDescription`, or a robot data file
(:mod:`annsym.robots.robot_file`); no code changes. Arms given by joint origins and axes
(URDF) are :class:`annsym.robots.chain.ChainDescription`.

Units: metres, radians, kilograms, kg·m², N·m, N·m·s/rad, seconds.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from annsym.robots.common import (
    Length,
    check_common,
    check_drive,
    check_inertia_tensor,
    check_joints_move_inertia,
    check_mass,
    check_vector,
)

#: joint types of a DH row
DH_JOINT_TYPES = ("revolute", "prismatic")


@dataclass(frozen=True)
class DHLink:
    """One row of a standard DH table, ``A_i = Rz(θ_i) Tz(d_i) Tx(a_i) Rx(α_i)``.

    ``joint="revolute"``: θ_i = q_i + ``theta_offset`` [rad], d_i = ``d``.
    ``joint="prismatic"``: d_i = q_i + ``d`` [m] (``d`` must then be a number), θ_i =
    ``theta_offset``. ``d`` and ``a`` [m] are numbers or names of uncertain parameters;
    ``alpha`` [rad] is a number.
    """

    d: Length = 0.0
    a: Length = 0.0
    alpha: float = 0.0
    theta_offset: float = 0.0
    joint: str = "revolute"

    def __post_init__(self) -> None:
        if self.joint not in DH_JOINT_TYPES:
            raise ValueError(f"DHLink.joint must be one of {DH_JOINT_TYPES}, got {self.joint!r}")
        for label in ("d", "a"):
            value = getattr(self, label)
            if isinstance(value, str):
                if not value:
                    raise ValueError(f"DHLink.{label}: a parameter name must not be empty")
            else:
                check_vector("DHLink", label, (value,), 1)
        check_vector("DHLink", "alpha, theta_offset", (self.alpha, self.theta_offset), 2)
        if self.joint == "prismatic" and isinstance(self.d, str):
            raise ValueError(f"DHLink.d: a prismatic joint needs a numeric offset d, got the name {self.d!r}")

    @property
    def prismatic(self) -> bool:
        """True for a prismatic joint (q_i is the length d_i)."""
        return self.joint == "prismatic"


@dataclass(frozen=True)
class LinkInertia:
    """Rigid-body data of one link, in that link's frame (DH frame, or URDF link frame).

    ``mass`` [kg]; ``com`` [m] the centre of mass; ``inertia`` [kg m²] the moments
    (Ixx, Iyy, Izz) and ``products`` [kg m²] the products (Ixy, Ixz, Iyz) of the inertia
    tensor about the centre of mass, axes parallel to the link frame (URDF sign convention:
    the tensor is [[Ixx, Ixy, Ixz], [Ixy, Iyy, Iyz], [Ixz, Iyz, Izz]]). Principal axes
    parallel to the link frame: products zero (the default).
    """

    mass: float
    com: tuple[float, float, float]
    inertia: tuple[float, float, float]
    products: tuple[float, float, float] = (0.0, 0.0, 0.0)
    published: str = ""

    def __post_init__(self) -> None:
        check_mass("LinkInertia", self.mass)
        check_vector("LinkInertia", "com", self.com, 3)
        check_vector("LinkInertia", "inertia", self.inertia, 3)
        check_vector("LinkInertia", "products", self.products, 3)
        if not isinstance(self.published, str):
            raise ValueError(f"LinkInertia: published must be a string (the source), got {self.published!r}")
        check_inertia_tensor("LinkInertia", self.tensor, self.published)

    @property
    def tensor(self) -> np.ndarray:
        """The 3×3 inertia tensor [kg m²] about the centre of mass, link-frame axes."""
        (ixx, iyy, izz), (ixy, ixz, iyz) = self.inertia, self.products
        return np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]], dtype=float)

    @classmethod
    def from_tensor(cls, mass: float, com: tuple[float, float, float], tensor: np.ndarray) -> LinkInertia:
        """From a full 3×3 tensor [kg m²] (symmetrised; entries of ±0 become 0)."""
        t = 0.5 * (np.asarray(tensor, dtype=float) + np.asarray(tensor, dtype=float).T) + 0.0
        return cls(
            float(mass),
            (float(com[0]), float(com[1]), float(com[2])),
            (float(t[0, 0]), float(t[1, 1]), float(t[2, 2])),
            (float(t[0, 1]), float(t[0, 2]), float(t[1, 2])),
        )


@dataclass(frozen=True)
class JointDrive:
    """Motor and transmission of one actuated joint (motor-side values).

    ``motor_inertia`` Jm [kg m²], ``gear_ratio`` G [-] (signed), ``viscous`` B
    [N m s/rad], ``coulomb_pos``/``coulomb_neg`` Tc+ / Tc− [N m]. Reflected to the link
    side: inertia Jm G², viscous B G², Coulomb |G| Tc (SPEC §2).
    """

    motor_inertia: float = 0.0
    gear_ratio: float = 1.0
    viscous: float = 0.0
    coulomb_pos: float = 0.0
    coulomb_neg: float = 0.0

    def __post_init__(self) -> None:
        check_drive("JointDrive", self.motor_inertia, self.gear_ratio, self.viscous, self.coulomb_pos, self.coulomb_neg)

    @property
    def reflected_inertia(self) -> float:
        """Jm G² [kg m²]: the motor's inertia seen at the link (SPEC §2)."""
        return self.motor_inertia * self.gear_ratio**2


@dataclass(frozen=True)
class RobotDescription:
    """Everything the symbolic model needs to know about one manipulator given by DH rows.

    ``dh`` lists all links of the chain; only the first ``n_actuated`` joints move, the
    rest are locked at q = 0 (and ride rigidly on the last actuated link). The task-space
    vector x ∈ R^m is the end-effector position (origin of the last DH frame) restricted
    to ``task_axes`` of the base frame. ``joint_names`` default to "joint1".."jointN";
    ``effort_limits`` [N m, or N for a prismatic joint] and ``velocity_limits`` [rad/s or
    m/s] are empty when unknown.
    """

    name: str
    dh: tuple[DHLink, ...]
    links: tuple[LinkInertia, ...]
    drives: tuple[JointDrive, ...]
    n_actuated: int
    phi_names: tuple[str, ...]
    phi_true: tuple[float, ...]
    phi_lo: tuple[float, ...]
    phi_hi: tuple[float, ...]
    phi0: tuple[float, ...]
    task_axes: tuple[int, ...] = (0, 1, 2)
    gravity: tuple[float, float, float] = (0.0, 0.0, -9.81)
    joint_ranges: tuple[tuple[float, float], ...] = field(default=())
    reference: str = ""
    joint_names: tuple[str, ...] = ()
    effort_limits: tuple[float, ...] = ()
    velocity_limits: tuple[float, ...] = ()
    #: why ``task_axes`` are what they are when the loader chose them (a planar arm), else ""
    task_axes_rule: str = ""

    def __post_init__(self) -> None:
        n_links = len(self.dh)
        if len(self.links) != n_links:
            raise ValueError(f"{self.name}: {len(self.links)} inertias for {n_links} DH rows")
        if not 1 <= self.n_actuated <= n_links:
            raise ValueError(f"{self.name}: n_actuated must be in 1..{n_links}")
        if len(self.drives) != self.n_actuated:
            raise ValueError(f"{self.name}: need one JointDrive per actuated joint")
        if not self.joint_names:
            # frozen: the default names are filled in once, here
            object.__setattr__(self, "joint_names", tuple(f"joint{i + 1}" for i in range(self.n_actuated)))
        used = {x for row in self.dh for x in (row.d, row.a) if isinstance(x, str)}
        check_common(self, used)
        check_joints_move_inertia(
            self.name,
            self.joint_names,
            [row.prismatic for row in self.dh[: self.n_actuated]],
            [self.links[i:] for i in range(self.n_actuated)],
            [d.reflected_inertia for d in self.drives],
        )

    @property
    def n(self) -> int:
        """Number of actuated joints n."""
        return self.n_actuated

    @property
    def m(self) -> int:
        """Task-space dimension m."""
        return len(self.task_axes)

    @property
    def p(self) -> int:
        """Number of uncertain kinematic parameters p."""
        return len(self.phi_names)


#: a DH twist α counts as 0 or ±π (consecutive joint axes parallel) within this [rad]
PLANAR_TWIST_ABS = 1e-9


def planar_dh_task_axes(rows: tuple[DHLink, ...]) -> tuple[tuple[int, int], str] | None:
    """The task axes of a planar DH arm and the rule that chose them, or None: when every
    actuated row is revolute and every twist α before the last of them is 0 or ±π, all joint
    axes are parallel to the base z axis and the tip moves in a plane parallel to x, y (a third
    task axis would make J rank-deficient everywhere)."""
    if any(row.prismatic for row in rows):
        return None
    for row in rows[:-1]:
        twist = math.remainder(float(row.alpha), math.pi)
        if abs(twist) > PLANAR_TWIST_ABS:
            return None
    return (0, 1), "every joint axis is parallel to z: the tip moves in the xy plane"
