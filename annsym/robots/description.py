"""Robot descriptions as frozen, validated data.

A robot is described by its Denavit–Hartenberg table, the inertial data of each link and
the drive data (motor inertia, gear ratio, friction) of each actuated joint. Lengths that
are *uncertain* (the kinematic parameter vector φ_J of the paper, eq. 2) are given by name
instead of by value; their true values live in ``phi_true``. A new robot is a new data
module that builds one :class:`RobotDescription`; no code changes.

Units: metres, radians, kilograms, kg·m², N·m, N·m·s/rad, seconds.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

#: A DH length is either a number [m] or the name of an uncertain parameter of φ_J.
Length = float | str


@dataclass(frozen=True)
class DHLink:
    """One row of a standard DH table, ``A_i = Rz(θ_i) Tz(d_i) Tx(a_i) Rx(α_i)``.

    θ_i = q_i + ``theta_offset`` [rad]; ``d`` and ``a`` [m] are numbers or names of
    uncertain parameters; ``alpha`` [rad] is a number.
    """

    d: Length = 0.0
    a: Length = 0.0
    alpha: float = 0.0
    theta_offset: float = 0.0


@dataclass(frozen=True)
class LinkInertia:
    """Rigid-body data of one link, in that link's DH frame.

    ``mass`` [kg]; ``com`` [m] the centre of mass; ``inertia`` [kg m²] the principal
    moments (Ixx, Iyy, Izz) about the centre of mass, axes parallel to the link frame.
    """

    mass: float
    com: tuple[float, float, float]
    inertia: tuple[float, float, float]

    def __post_init__(self) -> None:
        if self.mass < 0:
            raise ValueError(f"link mass must be >= 0, got {self.mass}")
        if len(self.com) != 3 or len(self.inertia) != 3:
            raise ValueError("com and inertia must each have 3 entries")
        if min(self.inertia) < 0:
            raise ValueError(f"principal inertias must be >= 0, got {self.inertia}")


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
        if self.motor_inertia < 0 or self.viscous < 0:
            raise ValueError("motor inertia and viscous friction must be >= 0")
        if self.coulomb_pos < 0 or self.coulomb_neg > 0:
            raise ValueError("Coulomb friction needs Tc+ >= 0 and Tc- <= 0")


@dataclass(frozen=True)
class RobotDescription:
    """Everything the symbolic model needs to know about one manipulator.

    ``dh`` lists all links of the chain; only the first ``n_actuated`` joints move, the
    rest are locked at q = 0 (and ride rigidly on the last actuated link). The task-space
    vector x ∈ R^m is the end-effector position (origin of the last DH frame) restricted
    to ``task_axes`` of the base frame.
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

    def __post_init__(self) -> None:
        n_links = len(self.dh)
        if len(self.links) != n_links:
            raise ValueError(f"{self.name}: {len(self.links)} inertias for {n_links} DH rows")
        if not 1 <= self.n_actuated <= n_links:
            raise ValueError(f"{self.name}: n_actuated must be in 1..{n_links}")
        if len(self.drives) != self.n_actuated:
            raise ValueError(f"{self.name}: need one JointDrive per actuated joint")
        p = len(self.phi_names)
        for label in ("phi_true", "phi_lo", "phi_hi", "phi0"):
            if len(getattr(self, label)) != p:
                raise ValueError(f"{self.name}: {label} must have {p} entries")
        lo, hi = np.asarray(self.phi_lo), np.asarray(self.phi_hi)
        if np.any(lo > hi):
            raise ValueError(f"{self.name}: phi_lo must be <= phi_hi")
        for label in ("phi_true", "phi0"):
            v = np.asarray(getattr(self, label))
            if np.any(v < lo) or np.any(v > hi):
                raise ValueError(f"{self.name}: {label} must lie in [phi_lo, phi_hi]")
        used = {x for row in self.dh for x in (row.d, row.a) if isinstance(x, str)}
        if used != set(self.phi_names):
            raise ValueError(f"{self.name}: DH names {sorted(used)} != phi_names")
        if not set(self.task_axes) <= {0, 1, 2} or len(set(self.task_axes)) != len(self.task_axes):
            raise ValueError(f"{self.name}: task_axes must be distinct entries of 0, 1, 2")
        if len(self.task_axes) > self.n_actuated:
            raise ValueError(f"{self.name}: m = {len(self.task_axes)} exceeds n = {self.n_actuated}")
        if self.joint_ranges and len(self.joint_ranges) != self.n_actuated:
            raise ValueError(f"{self.name}: joint_ranges needs one (lo, hi) per actuated joint")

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
