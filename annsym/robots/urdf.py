"""A serial chain from a URDF file (SPEC §8), read with ``yourdfpy`` (meshes never loaded).

:func:`chain_from_urdf` cuts the kinematic tree at a base and a tip link and returns a
:class:`~annsym.robots.chain.ChainDescription`:

- the chain's joints from base to tip (fixed ones included, also after the last actuated
  joint; revolute, continuous, prismatic and fixed are supported),
- every link off the chain — other branches (a gripper's fingers), bodies below the tip —
  rides rigidly on the chain link where its branch starts: its joints are locked at q = 0
  and its inertia merged into that link (parallel-axis theorem), so the dynamics are those of
  the locked tree; links above the base do not move and are left out,
- inertials from ``<inertial>`` (origin xyz + rpy, mass, the full tensor incl. products),
- drives from ``<dynamics damping friction>``: viscous = damping [N m s/rad], Coulomb
  ±friction [N m], gear ratio 1, no motor inertia (a URDF has none),
- joint ranges from ``<limit lower upper>`` (continuous joints: [−π, π]), effort and velocity
  limits from ``<limit effort velocity>`` (empty when not every actuated joint gives them),
- the uncertain parameters φ_J: translation components of the joint origins on the chain,
  named ``"<joint>.origin.<x|y|z>"``.

Errors are :class:`~annsym.robots.common.RobotFileError` (a ``ValueError``), one line
naming the file and the joint or link.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from annsym.robots.chain import (
    ACTUATED_TYPES,
    AXES,
    JOINT_TYPES,
    ChainDescription,
    ChainJoint,
    merge_inertias,
    rpy_matrix,
    snap,
)
from annsym.robots.common import GRAVITY, PHI_ERROR, PHI_MARGIN, RobotFileError, parse_task_axes, phi_box
from annsym.robots.description import JointDrive, LinkInertia

if TYPE_CHECKING:
    import yourdfpy

#: range [rad] of a continuous joint (and of a revolute joint whose URDF gives no limits),
#: used for random samples
CONTINUOUS_RANGE = (-math.pi, math.pi)
#: two unit vectors are parallel when their cross product is below this (a translation
#: along every preceding joint axis never moves: its column of Y_J is zero)
PARALLEL_ABS = 1e-12
#: joint axes (unit vectors in the base frame at q = 0, from snapped rotations) count as
#: parallel, or a prismatic axis as perpendicular, within this [-] (:func:`planar_task_axes`)
PLANAR_AXIS_ABS = 1e-9
#: values of ``uncertain`` other than a list of names
UNCERTAIN_MODES = ("auto", "all", "none")


def _load(path: Path) -> yourdfpy.URDF:
    import yourdfpy  # lazily: it takes a second to import, and only URDF users need it
    from lxml import etree  # yourdfpy's XML parser

    from annsym.budget import BudgetError, read_limited

    if not path.is_file():
        raise RobotFileError(f"{path}: no such file")
    try:
        read_limited(path, "urdf")
    except BudgetError as exc:
        raise RobotFileError(str(exc)) from exc
    try:
        # Well-formed XML first: yourdfpy would otherwise "recover" a broken file silently.
        tree = etree.parse(str(path))
    except etree.XMLSyntaxError as exc:
        raise RobotFileError(f"{path}: not well-formed XML ({exc})") from exc
    _check_numbers(path, tree.getroot())
    try:
        return yourdfpy.URDF.load(
            str(path),
            build_scene_graph=False,
            build_collision_scene_graph=False,
            load_meshes=False,
            load_collision_meshes=False,
        )
    except Exception as exc:  # yourdfpy/lxml raise many types for a broken file
        raise RobotFileError(f"{path}: not a readable URDF ({type(exc).__name__}: {exc})") from exc


#: numeric attributes of the elements of a <link> or <joint> that the chain reads, by tag:
#: (attribute, number of values)
NUMERIC_ATTRIBUTES = {
    "mass": (("value", 1),),
    "inertia": tuple((k, 1) for k in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")),
    "origin": (("xyz", 3), ("rpy", 3)),
    "axis": (("xyz", 3),),
    "limit": (("lower", 1), ("upper", 1), ("effort", 1), ("velocity", 1)),
    "dynamics": (("damping", 1), ("friction", 1)),
}


def _check_numbers(path: Path, root: object) -> None:
    """Every numeric attribute of the links and joints (:data:`NUMERIC_ATTRIBUTES`) holds
    finite numbers; RobotFileError naming the file, the link or joint, the element and the
    value as written."""
    for owner in root.iter("link", "joint"):  # type: ignore[attr-defined]
        kind, name = owner.tag, owner.get("name", "?")
        for element in owner.iter(*NUMERIC_ATTRIBUTES):
            for attr, size in NUMERIC_ATTRIBUTES[element.tag]:
                written = element.get(attr)
                if written is None:
                    continue
                parts = written.split()
                try:
                    values = [float(v) for v in parts]
                except ValueError:
                    values = []
                if len(values) != size or not all(math.isfinite(v) for v in values):
                    want = "a finite number" if size == 1 else f"{size} finite numbers"
                    raise RobotFileError(f"{path}: {kind} {name!r}: <{element.tag} {attr}={written!r}>: must be {want}")


def _check_link(path: Path, link: yourdfpy.Link) -> None:
    """The link's own inertial (before any merging) is a rigid body's: mass >= 0, a positive
    semidefinite tensor obeying the triangle inequality (the rules of LinkInertia);
    RobotFileError naming the file, the link and the values as written."""
    inertial = link.inertial
    if inertial is None or inertial.mass is None:
        return
    tensor = np.zeros((3, 3)) if inertial.inertia is None else np.asarray(inertial.inertia, dtype=float)
    try:  # the tensor as written (in the inertial's own axes: the rules do not depend on them)
        LinkInertia.from_tensor(float(inertial.mass), (0.0, 0.0, 0.0), tensor)
    except ValueError as exc:
        raise RobotFileError(f"{path}: link {link.name!r}: {str(exc).removeprefix('LinkInertia: ')}") from exc


def _drive(path: Path, joint: yourdfpy.Joint) -> JointDrive:
    """The drive of an actuated joint from its <dynamics damping friction> (the rules of
    JointDrive); RobotFileError naming the file, the joint and the value."""
    dyn = joint.dynamics
    damping = _number(dyn.damping if dyn else None)
    friction = _number(dyn.friction if dyn else None)
    if friction < 0:
        raise RobotFileError(f"{path}: joint {joint.name!r}: <dynamics friction>: must be >= 0, got {friction!r}")
    try:
        return JointDrive(
            motor_inertia=0.0, gear_ratio=1.0, viscous=damping, coulomb_pos=friction, coulomb_neg=-friction
        )
    except ValueError as exc:
        message = str(exc).removeprefix("JointDrive: ").replace("viscous", "<dynamics damping> (viscous)")
        raise RobotFileError(f"{path}: joint {joint.name!r}: {message}") from exc


#: origin angles this close to a multiple of π/2 [rad] are that multiple: URDFs write π/2 and π
#: with 11 or 12 digits (1.57079632679, 3.14159265359: UR, Kinova, TIAGo, Baxter, Talos,
#: SO-101), whose cosines leave residues of 1e-12 that are the decimal's rounding, not
#: geometry. Kept, products of a few of them end up in M(q) as constants no float can hold
#: (6e-52 for the Kinova, which the float plant of its firmware refused). Far below any
#: URDF's stated precision.
RIGHT_ANGLE_ABS = 1e-9


def _right_angle(angle: float) -> float:
    """``angle`` [rad], or the multiple of π/2 within RIGHT_ANGLE_ABS of it."""
    k = round(angle / (math.pi / 2))
    return k * (math.pi / 2) if abs(angle - k * (math.pi / 2)) < RIGHT_ANGLE_ABS else angle


def _origin(matrix: np.ndarray | None) -> tuple[np.ndarray, np.ndarray, tuple[float, float, float]]:
    """(translation (3), rotation (3×3), rpy) of a URDF origin (yourdfpy gives a 4×4 matrix);
    angles within RIGHT_ANGLE_ABS of a multiple of π/2 are snapped to it, R with them."""
    T = np.eye(4) if matrix is None else np.asarray(matrix, dtype=float)
    R = T[:3, :3]
    # R = Rz(yaw) Ry(pitch) Rx(roll). Roll and pitch are read from Rz(−yaw) R, whose entries
    # are O(1): well conditioned also near pitch = ±π/2, where yaw alone is ill defined.
    yaw = math.atan2(R[1, 0], R[0, 0])
    A = np.array([[math.cos(yaw), math.sin(yaw), 0.0], [-math.sin(yaw), math.cos(yaw), 0.0], [0.0, 0.0, 1.0]]) @ R
    pitch = math.atan2(-A[2, 0], A[0, 0])
    roll = math.atan2(-A[1, 2], A[1, 1])
    rpy = (roll, pitch, yaw)
    snapped = tuple(_right_angle(a) for a in rpy)
    if snapped != rpy:
        return T[:3, 3].copy(), rpy_matrix(snapped), snapped  # type: ignore[arg-type]
    return T[:3, 3].copy(), R.copy(), rpy


def _inertial(link: yourdfpy.Link) -> tuple[float, np.ndarray, np.ndarray]:
    """(mass [kg], com (3) [m], tensor about the com in link axes (3×3) [kg m²]) of a link."""
    inertial = link.inertial
    if inertial is None or inertial.mass is None:
        return 0.0, np.zeros(3), np.zeros((3, 3))
    t, R, _ = _origin(inertial.origin)
    tensor = np.zeros((3, 3)) if inertial.inertia is None else np.asarray(inertial.inertia, dtype=float)
    return float(inertial.mass), t, R @ tensor @ R.T


def _number(value: object, default: float = 0.0) -> float:
    """A URDF attribute as float (yourdfpy keeps <dynamics> attributes as strings)."""
    return default if value is None else float(value)


def _transform_part(part: tuple[float, np.ndarray, np.ndarray], R: np.ndarray, t: np.ndarray) -> tuple:
    m, c, inertia = part
    return m, R @ c + t, R @ inertia @ R.T


def chain_from_urdf(
    path: str | Path,
    *,
    tip: str | None = None,
    base: str | None = None,
    uncertain: str | Sequence[str] = "auto",
    phi_error: float = PHI_ERROR,
    phi_margin: float = PHI_MARGIN,
    task_axes: str | Sequence[int | str] | None = None,
) -> ChainDescription:
    """The serial chain of the URDF ``path`` from ``base`` to ``tip`` (module docstring).

    ``base`` defaults to the root link; ``tip`` to the only leaf below the base (required
    when there are several). ``uncertain``: a list of names ``"<joint>.origin.<x|y|z>"``
    (or one comma-separated string), or

    - ``"auto"``: every non-zero translation component of the chain's joint origins that the
      Jacobian depends on (components along all preceding joint axes, e.g. the base height,
      only shift x by a constant: their column of Y_J is zero and they can never be adapted),
    - ``"all"``: every non-zero translation component of the chain (SPEC §8's literal rule),
    - ``"none"``: refused, the controller needs p >= 1.

    Bounds and initial estimates: :func:`annsym.robots.common.phi_box` with ``phi_error``
    and ``phi_margin``. ``task_axes``: tip-position axes of the base frame ("xyz" or indices);
    None: x, y, z, or the plane of motion of a planar chain (:func:`planar_task_axes`; the
    description's ``task_axes_rule`` then says so).
    """
    path = Path(path)
    robot = _load(path).robot
    links = {link.name: link for link in robot.links}
    parent_joint: dict[str, object] = {}
    child_joints: dict[str, list] = {name: [] for name in links}
    for joint in robot.joints:
        for end in (joint.parent, joint.child):
            if end not in links:
                raise RobotFileError(f"{path}: joint {joint.name!r} refers to the unknown link {end!r}")
        if joint.child in parent_joint:
            raise RobotFileError(f"{path}: link {joint.child!r} has two parent joints: not a tree")
        parent_joint[joint.child] = joint
        child_joints[joint.parent].append(joint)

    roots = [name for name in links if name not in parent_joint]
    if base is None:
        if len(roots) != 1:
            raise RobotFileError(
                f"{path}: {len(roots)} root links ({', '.join(roots)}); choose the base link (base=, --base)"
            )
        base = roots[0]
    elif base not in links:
        raise RobotFileError(f"{path}: base link {base!r} not found; links: {', '.join(links)}")

    below: list[str] = []  # links of the subtree under base, depth first
    stack = [base]
    while stack:
        name = stack.pop()
        below.append(name)
        stack.extend(j.child for j in reversed(child_joints[name]))
    if len(below) == 1:
        raise RobotFileError(f"{path}: no joint below the base link {base!r}")
    leaves = [name for name in below if not child_joints[name] and name != base]
    if tip is None:
        if len(leaves) != 1:
            raise RobotFileError(
                f"{path}: the tree below {base!r} has {len(leaves)} leaves ({', '.join(leaves)}); "
                "choose the tip link (tip=, --tip)"
            )
        tip = leaves[0]
    elif tip not in links:
        raise RobotFileError(f"{path}: tip link {tip!r} not found; links below {base!r}: {', '.join(below[1:])}")
    elif tip not in below or tip == base:
        raise RobotFileError(
            f"{path}: tip link {tip!r} is not below the base {base!r}; choose from {', '.join(below[1:])}"
        )

    chain = []  # URDF joints from base to tip
    name = tip
    while name != base:
        chain.append(parent_joint[name])
        name = chain[-1].parent
    chain.reverse()
    for joint in chain:
        if joint.type not in JOINT_TYPES:
            raise RobotFileError(
                f"{path}: joint {joint.name!r} on the chain is {joint.type!r}; supported: {', '.join(JOINT_TYPES)}"
            )
        if joint.mimic is not None and joint.type in ACTUATED_TYPES:
            raise RobotFileError(f"{path}: joint {joint.name!r} on the chain mimics {joint.mimic.joint!r}: unsupported")
    actuated = [j for j in chain if j.type in ACTUATED_TYPES]
    if not actuated:
        raise RobotFileError(f"{path}: the chain {base!r} -> {tip!r} has no actuated joint")

    # Inertia of each chain link plus everything riding on it off the chain (locked at q = 0).
    chain_joint_names = {j.name for j in chain}

    def subtree(link_name: str) -> list[tuple[float, np.ndarray, np.ndarray]]:
        _check_link(path, links[link_name])  # a link that moves with the chain, as written
        parts = [_inertial(links[link_name])]
        for joint in child_joints[link_name]:
            if joint.name in chain_joint_names:
                continue
            t, R, _ = _origin(joint.origin)  # q = 0: the joint's motion is the identity
            parts += [_transform_part(part, R, t) for part in subtree(joint.child)]
        return parts

    # only the links that move with the chain are checked: a body riding on the base (a head's
    # sensor mount beside the arm) is not part of the model
    inertias = []
    for joint in chain:
        mass, com, tensor = merge_inertias(subtree(joint.child))
        inertias.append(LinkInertia.from_tensor(mass, com, tensor))

    drives, ranges, efforts, velocities = [], [], [], []
    for joint in actuated:
        drives.append(_drive(path, joint))
        limit = joint.limit
        lower = None if limit is None else limit.lower
        upper = None if limit is None else limit.upper
        if joint.type == "continuous" or (
            joint.type == "revolute" and not (lower is not None and upper is not None and lower < upper)
        ):
            ranges.append(CONTINUOUS_RANGE)
        elif lower is None or upper is None or not lower < upper:
            raise RobotFileError(f"{path}: prismatic joint {joint.name!r} needs <limit lower upper> with lower < upper")
        else:
            ranges.append((float(lower), float(upper)))
        efforts.append(_number(None if limit is None else limit.effort))
        velocities.append(_number(None if limit is None else limit.velocity))

    # Geometry: every translation component gets a name; the uncertain ones stay names.
    components: list[tuple[str, float]] = []
    joints_geometry = []
    for joint in chain:
        t, R, rpy = _origin(joint.origin)
        axis = np.asarray(joint.axis if joint.axis is not None else (1.0, 0.0, 0.0), dtype=float)
        if joint.type in ACTUATED_TYPES:
            norm = float(np.linalg.norm(axis))
            if norm == 0.0:
                raise RobotFileError(f"{path}: joint {joint.name!r} has a zero axis")
            axis = axis / norm
        else:
            axis = np.array([0.0, 0.0, 1.0])  # unused; URDFs write anything here
        joints_geometry.append((joint, t, snap(R), rpy, axis))
        components += [(f"{joint.name}.origin.{AXES[k]}", float(t[k])) for k in range(3)]
    values = dict(components)

    if isinstance(uncertain, str) and uncertain in UNCERTAIN_MODES:
        if uncertain == "none":
            raise RobotFileError(f"{path}: uncertain='none' gives p = 0; the controller needs at least one parameter")
        if uncertain == "all":
            names = [name for name, v in components if v != 0.0]
        else:
            names = [name for name, v in components if v != 0.0 and _moves(name, joints_geometry)]
    else:
        names = [s.strip() for s in uncertain.split(",")] if isinstance(uncertain, str) else list(uncertain)
        names = [s for s in names if s]
        for name in names:
            if name not in values:
                valid = ", ".join(n for n, _ in components)
                raise RobotFileError(f"{path}: uncertain parameter {name!r} is not on the chain; valid: {valid}")
        if len(set(names)) != len(names):
            raise RobotFileError(f"{path}: uncertain parameters are named twice: {names}")
    if not names:
        raise RobotFileError(f"{path}: no uncertain parameter (p = 0); the controller needs at least one")

    chain_joints = []
    for joint, t, _, rpy, axis in joints_geometry:
        xyz = tuple(
            f"{joint.name}.origin.{AXES[k]}" if f"{joint.name}.origin.{AXES[k]}" in names else float(t[k])
            for k in range(3)
        )
        chain_joints.append(ChainJoint(joint.name, joint.type, xyz, rpy, tuple(float(a) for a in axis)))

    phi_true = tuple(values[name] for name in names)
    rule = ""
    if task_axes is None:
        task_axes, rule = planar_task_axes(joints_geometry) or ((0, 1, 2), "")
    try:
        lo, hi, phi0 = phi_box(phi_true, phi_error, phi_margin)
        return ChainDescription(
            name=robot.name or path.stem,
            joints=tuple(chain_joints),
            links=tuple(inertias),
            drives=tuple(drives),
            phi_names=tuple(names),
            phi_true=phi_true,
            phi_lo=lo,
            phi_hi=hi,
            phi0=phi0,
            task_axes=parse_task_axes(task_axes),
            gravity=GRAVITY,
            joint_ranges=tuple(ranges),
            effort_limits=tuple(efforts) if min(efforts) > 0 else (),
            velocity_limits=tuple(velocities) if min(velocities) > 0 else (),
            base_link=base,
            tip_link=tip,
            reference=f"URDF {path.name}, chain {base} -> {tip}",
            task_axes_rule=rule,
        )
    except RobotFileError:
        raise
    except ValueError as exc:
        raise RobotFileError(f"{path}: {exc}") from exc


def planar_task_axes(joints_geometry: list) -> tuple[tuple[int, int], str] | None:
    """The task axes of a planar chain and the rule that chose them, or None.

    A chain whose revolute axes are all parallel to one direction a of the base frame (at
    q = 0, hence at every q: a rotation about a keeps a fixed) and whose prismatic axes are all
    perpendicular to it moves its tip in a plane normal to a: a third task axis would make J
    rank-deficient everywhere. The task axes are then the two base axes left when the one
    nearest a is dropped (e.g. x and z for axes along y).
    """
    R = np.eye(3)
    revolute, prismatic = [], []
    for joint, _, R_origin, _, axis in joints_geometry:
        R = R @ R_origin  # the joint's motion is the identity at q = 0
        if joint.type in ("revolute", "continuous"):
            revolute.append(R @ axis)
        elif joint.type == "prismatic":
            prismatic.append(R @ axis)
    if not revolute:
        return None
    a = revolute[0] / np.linalg.norm(revolute[0])
    if any(np.linalg.norm(np.cross(a, v)) > PLANAR_AXIS_ABS for v in revolute[1:]):
        return None
    if any(abs(float(a @ v)) > PLANAR_AXIS_ABS for v in prismatic):
        return None
    dropped = int(np.argmax(np.abs(a)))
    axes = tuple(k for k in range(3) if k != dropped)
    names = "".join(AXES[k] for k in axes)
    rule = f"every joint axis is parallel to {AXES[dropped]}: the tip moves in the {names} plane"
    return axes, rule  # type: ignore[return-value]


def _moves(name: str, joints_geometry: list) -> bool:
    """Whether the translation component ``name`` moves with some joint (else J ignores it).

    Component e of joint k's origin (parent-frame coordinates) reaches the base through the
    joints before k; it is constant iff, walking back, it is parallel to the axis of every
    revolute joint it passes (Rot(a, q) a = a; translations and fixed rotations keep it
    constant).
    """
    joint_name, _, axis_name = name.rsplit(".", 2)
    k = next(i for i, (j, *_rest) in enumerate(joints_geometry) if j.name == joint_name)
    v = np.eye(3)[AXES.index(axis_name)]
    for joint, _, R, _, axis in reversed(joints_geometry[:k]):
        # v is in joint's child frame: Rot(a, q) acts on it first, then the origin rotation.
        if joint.type in ("revolute", "continuous") and np.linalg.norm(np.cross(v, axis)) > PARALLEL_ABS:
            return True
        v = R @ v
    return False
