"""Reading a serial chain out of a URDF (SPEC §8): the cut, the merged bodies, the uncertain
parameters, the robot data kept, and the errors a user sees.

Most tests use ``tests/data/robots/scara.urdf`` (an RRPR SCARA: world → mount (fixed) →
shoulder, elbow, quill (prismatic), wrist → tool_flange (fixed) → tool0, with a camera fixed
on link2 and a prismatic finger below tool0); small URDFs for the error cases are written
by the tests themselves.
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import casadi as ca
import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from annsym import kinematics as kin
from annsym import verify
from annsym.robot import RobotModel
from annsym.robots import ChainDescription, ChainJoint, JointDrive, LinkInertia, RobotFileError, load_robot
from annsym.robots.chain import merge_inertias, rpy_matrix
from annsym.robots.common import PHI_ERROR, PHI_MARGIN
from annsym.robots.urdf import CONTINUOUS_RANGE, chain_from_urdf
from tests import tolerances as tol

SCARA = Path(__file__).resolve().parents[1] / "data" / "robots" / "scara.urdf"


@pytest.fixture(scope="module")
def scara() -> ChainDescription:
    return chain_from_urdf(SCARA, tip="tool0")


def write_urdf(tmp_path: Path, body: str, name: str = "arm.urdf") -> Path:
    """A URDF file with the given <robot> content."""
    path = tmp_path / name
    path.write_text(f'<?xml version="1.0"?>\n<robot name="t">\n{body}\n</robot>\n', encoding="utf-8")
    return path


def link(name: str, mass: float = 1.0) -> str:
    return (
        f'<link name="{name}"><inertial><origin xyz="0.1 0 0"/><mass value="{mass}"/>'
        '<inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>'
    )


def joint(name: str, kind: str, parent: str, child: str, xyz: str = "0 0 0.3", extra: str = "") -> str:
    limit = '<limit lower="-1" upper="1" effort="10" velocity="2"/>' if kind in ("revolute", "prismatic") else ""
    return (
        f'<joint name="{name}" type="{kind}"><parent link="{parent}"/><child link="{child}"/>'
        f'<origin xyz="{xyz}"/><axis xyz="0 1 0"/>{limit}{extra}</joint>'
    )


TWO_LINK = (
    link("base")
    + link("l1")
    + link("l2")
    + joint("j1", "revolute", "base", "l1")
    + joint("j2", "revolute", "l1", "l2", "0.4 0 0.1")
)


# --- the cut ---------------------------------------------------------------------------------
def test_chain_runs_from_base_to_tip_with_fixed_joints(scara: ChainDescription) -> None:
    """SPEC §8: the chain holds every joint from the root to the tip link, the fixed mount
    before the first actuated joint and the fixed tool flange after the last one; the
    actuated joints are named as in the URDF, base to tip."""
    assert [j.name for j in scara.joints] == ["mount", "shoulder", "elbow", "quill", "wrist", "tool_flange"]
    assert [j.type for j in scara.joints] == ["fixed", "revolute", "revolute", "prismatic", "revolute", "fixed"]
    assert scara.joint_names == ("shoulder", "elbow", "quill", "wrist")
    assert (scara.n, scara.m, scara.base_link, scara.tip_link) == (4, 3, "world", "tool0")
    assert load_robot(SCARA, tip="tool0").joint_names == scara.joint_names


def test_tip_position_is_the_tip_links_origin(scara: ChainDescription) -> None:
    """Eq. (1): x = h(q) is the origin of the tip link, p = t_1 + A_1(t_2 + … + A_n t_tip)
    (SPEC §8), here written out with scipy rotations at q = (0.3, −0.5, 0.1, 0.8)."""
    q = np.array([0.3, -0.5, 0.1, 0.8])
    T = np.eye(4)
    qi = iter(q)
    for j in scara.joints:
        A = np.eye(4)
        A[:3, :3] = Rotation.from_euler("xyz", j.rpy).as_matrix()
        A[:3, 3] = [scara.phi_true[scara.phi_names.index(x)] if isinstance(x, str) else x for x in j.xyz]
        if j.type == "revolute":
            A[:3, :3] = A[:3, :3] @ Rotation.from_rotvec(next(qi) * np.array(j.axis)).as_matrix()
        elif j.type == "prismatic":
            A[:3, 3] += A[:3, :3] @ (next(qi) * np.array(j.axis))
        T = T @ A
    x = np.array(RobotModel(scara).fk(q, scara.phi_true)).ravel()
    np.testing.assert_allclose(x, T[:3, 3], rtol=0, atol=tol.FK_DH_ABS)


def test_base_may_be_a_link_inside_the_tree() -> None:
    """A chain from ``base`` = link1: the joints above it do not move and are left out."""
    desc = chain_from_urdf(SCARA, base="link1", tip="tool0")
    assert [j.name for j in desc.joints] == ["elbow", "quill", "wrist", "tool_flange"]
    assert desc.joint_names == ("elbow", "quill", "wrist")


def test_single_leaf_needs_no_tip(tmp_path: Path) -> None:
    """A tree with one leaf: the tip defaults to it, the base to the root."""
    desc = chain_from_urdf(write_urdf(tmp_path, TWO_LINK), task_axes="xz")
    assert desc.task_axes == (0, 2)
    assert (desc.base_link, desc.tip_link, desc.joint_names) == ("base", "l2", ("j1", "j2"))


# --- merged bodies ---------------------------------------------------------------------------
def _urdf_part(xyz: tuple, rpy: tuple, mass: float, com: tuple, com_rpy: tuple, tensor: np.ndarray) -> tuple:
    """(mass, com, tensor) of a URDF link placed at (xyz, rpy) in a chain link's frame."""
    R = Rotation.from_euler("xyz", rpy).as_matrix()
    Rc = Rotation.from_euler("xyz", com_rpy).as_matrix()
    return mass, R @ np.array(com) + np.array(xyz), R @ Rc @ tensor @ Rc.T @ R.T


def test_off_chain_and_below_tip_bodies_ride_on_their_chain_link(scara: ChainDescription) -> None:
    """The locked tree's dynamics: the camera (fixed on link2) is merged into link2, the
    finger (prismatic, below the tip, locked at q = 0) into tool0, by the parallel-axis
    theorem, with the numbers of scara.urdf (inertial origins rotated by their rpy)."""
    t = np.array
    link2 = _urdf_part(
        (0, 0, 0),
        (0, 0, 0),
        3.1,
        (0.13, -0.004, 0.03),
        (-0.1, 0.04, 0.2),
        t(
            [
                [0.0140082, -0.00953157, 0.00186173],
                [-0.00953157, 0.0590355, 7.3569e-05],
                [0.00186173, 7.3569e-05, 0.0579563],
            ]
        ),
    )
    camera = _urdf_part(
        (0.08, 0.04, -0.05),
        (0.3, -0.2, 1.1),
        0.35,
        (0.01, 0, 0.02),
        (0, 0.3, 0.1),
        t(
            [
                [0.000190855, 4.09922e-06, -2.80911e-05],
                [4.09922e-06, 0.000150411, -2.81851e-06],
                [-2.80911e-05, -2.81851e-06, 0.000108733],
            ]
        ),
    )
    mass = link2[0] + camera[0]
    com = (link2[0] * link2[1] + camera[0] * camera[1]) / mass
    tensor = sum(
        m * (np.dot(c - com, c - com) * np.eye(3) - np.outer(c - com, c - com)) + inertia
        for m, c, inertia in (link2, camera)
    )
    merged = scara.links[2]
    assert merged.mass == pytest.approx(3.45, abs=tol.MERGE_ABS)
    np.testing.assert_allclose(merged.com, com, rtol=0, atol=tol.MERGE_ABS)
    np.testing.assert_allclose(merged.tensor, tensor, rtol=0, atol=tol.MERGE_ABS)
    assert scara.links[-1].mass == pytest.approx(0.3 + 0.04, abs=tol.MERGE_ABS)


def test_merge_inertias_is_the_parallel_axis_theorem() -> None:
    """Two point masses m at ±d along x: total 2m at 0, tensor 2 m d² about y and z, 0 about x;
    a massless part adds its tensor only."""
    m, d = 1.5, 0.2
    point = np.zeros((3, 3))
    mass, com, tensor = merge_inertias([(m, (d, 0, 0), point), (m, (-d, 0, 0), point), (0.0, (5, 5, 5), np.eye(3))])
    assert mass == 2 * m
    np.testing.assert_allclose(com, 0, atol=tol.MERGE_ABS)
    np.testing.assert_allclose(tensor, np.diag([0, 2 * m * d**2, 2 * m * d**2]) + np.eye(3), atol=tol.MERGE_ABS)


def test_fixed_joints_after_an_actuated_one_are_lumped_into_one_body(scara: ChainDescription) -> None:
    """The dynamics see one body per actuated joint: tool0 (after the fixed flange) rides
    on link4, so M and P use four bodies, and the static base body none."""
    bodies = kin.moving_bodies(scara, ca.SX.sym("q", 4), ca.DM(scara.phi_true))
    assert len(bodies) == 4
    assert [b.mass for b in bodies] == pytest.approx([4.2, 3.45, 0.9, 0.6 + 0.34])


# --- uncertain parameters ------------------------------------------------------------------
def test_auto_takes_the_translations_the_jacobian_depends_on() -> None:
    """Property 1 (eq. 3), SPEC §8: with uncertain="all" every non-zero translation of the
    chain is in φ; "auto" keeps exactly those whose column of Y_J is not identically zero
    (the others lie along every preceding joint axis, e.g. the column height)."""
    every = RobotModel(chain_from_urdf(SCARA, tip="tool0", uncertain="all"))
    auto = chain_from_urdf(SCARA, tip="tool0")
    rng = np.random.default_rng(3)
    q, v = every.sample_joints(rng, 200), verify.sample_velocities(every, rng, 200)
    (Y,) = verify.evaluate(every.regressor, q, v)
    moving = {name for k, name in enumerate(every.description.phi_names) if np.max(np.abs(Y[:, :, k])) > 0}
    assert set(auto.phi_names) == moving
    assert "shoulder.origin.z" in set(every.description.phi_names) - moving
    assert auto.phi_names == tuple(n for n in every.description.phi_names if n in moving)  # chain order


def test_named_uncertain_parameters_and_default_box() -> None:
    """Named parameters keep their order; φ̂(0) = (1 − PHI_ERROR) φ, box φ ∓ PHI_MARGIN |φ|,
    ordered also for a negative value (mount.origin.y = −0.05 m)."""
    desc = chain_from_urdf(SCARA, tip="tool0", uncertain="tool_flange.origin.z, mount.origin.y")
    assert desc.phi_names == ("tool_flange.origin.z", "mount.origin.y")
    assert desc.phi_true == (0.08, -0.05)
    assert desc.phi0 == pytest.approx(((1 - PHI_ERROR) * 0.08, (1 - PHI_ERROR) * -0.05))
    assert desc.phi_lo == pytest.approx((0.08 * (1 - PHI_MARGIN), -0.05 * (1 + PHI_MARGIN)))
    assert desc.phi_hi == pytest.approx((0.08 * (1 + PHI_MARGIN), -0.05 * (1 - PHI_MARGIN)))
    other = chain_from_urdf(SCARA, tip="tool0", uncertain=["elbow.origin.x"], phi_error=0.1, phi_margin=0.3)
    assert (*other.phi0, *other.phi_lo, *other.phi_hi) == pytest.approx((0.2925, 0.2275, 0.4225))
    assert [j.xyz for j in desc.joints if j.name == "tool_flange"] == [(0.02, 0.0, "tool_flange.origin.z")]


# --- robot data kept -----------------------------------------------------------------------
def test_drives_ranges_and_limits_come_from_the_urdf(scara: ChainDescription) -> None:
    """<dynamics damping friction> -> viscous B and Coulomb ±Tc (gear 1, no motor inertia);
    <limit> -> joint ranges, effort and velocity limits of the actuated joints."""
    assert scara.drives[0] == JointDrive(
        motor_inertia=0.0, gear_ratio=1.0, viscous=0.8, coulomb_pos=0.4, coulomb_neg=-0.4
    )
    assert scara.drives[2] == JointDrive(0.0, 1.0, 20.0, 5.0, -5.0)
    assert scara.joint_ranges == ((-2.6, 2.6), (-2.5, 2.5), (-0.05, 0.2), (-3.0, 3.0))
    assert scara.effort_limits == (60.0, 30.0, 200.0, 8.0)
    assert scara.velocity_limits == (3.0, 4.0, 0.5, 6.0)


def test_continuous_joint_range_and_missing_data(tmp_path: Path) -> None:
    """A continuous joint samples in [−π, π]; without <dynamics> there is no friction, and
    without a <limit> on every joint the limits are unknown (empty)."""
    body = link("base") + link("l1") + link("l2") + joint("j1", "continuous", "base", "l1")
    body += joint("j2", "revolute", "l1", "l2", "0.4 0 0")
    desc = chain_from_urdf(write_urdf(tmp_path, body), task_axes="xz")
    assert desc.joint_ranges == (CONTINUOUS_RANGE, (-1.0, 1.0)) and CONTINUOUS_RANGE == (-math.pi, math.pi)
    assert desc.effort_limits == () and desc.velocity_limits == ()
    assert desc.drives == (JointDrive(), JointDrive())


def test_meshes_are_never_loaded(tmp_path: Path) -> None:
    """Visual and collision meshes that do not exist do not matter: only kinematics and
    inertials are read."""
    mesh = '<visual><geometry><mesh filename="package://nowhere/missing.stl"/></geometry></visual>'
    body = TWO_LINK.replace('<link name="l1">', f'<link name="l1">{mesh}')
    assert chain_from_urdf(write_urdf(tmp_path, body), task_axes="xz").n == 2


# --- descriptions are values -----------------------------------------------------------------
def test_descriptions_are_hashable_values(scara: ChainDescription) -> None:
    """Frozen dataclasses with tuple fields: two loads are equal with equal hashes."""
    again = chain_from_urdf(SCARA, tip="tool0")
    assert again == scara and hash(again) == hash(scara)
    assert {scara: 1}[again] == 1
    with pytest.raises(dataclasses.FrozenInstanceError):
        scara.name = "x"  # type: ignore[misc]


def test_rotations_are_snapped_to_exact_zeros_and_ones() -> None:
    """R(rpy) of (π, 0, 0) and (0, π/2, 0) has exact entries 0, ±1 (cos(π/2) = 6e-17 would
    otherwise make constant components look q-dependent)."""
    np.testing.assert_array_equal(rpy_matrix((math.pi, 0.0, 0.0)), np.diag([1.0, -1.0, -1.0]))
    np.testing.assert_array_equal(rpy_matrix((0.0, math.pi / 2, 0.0)), [[0, 0, 1], [0, 1, 0], [-1, 0, 0]])


def test_decimal_right_angles_are_right_angles() -> None:
    """URDFs write π/2 and π with 11 digits (the Kinova: rpy = "-1.57079632679 0 3.14159265359",
    whose cosines leave 4.9e-12 and 2.1e-12): the loader reads them as right angles, so R has
    exact entries 0, ±1 and the model holds no products of such residues (the Kinova's M(q) held
    a 6e-52 constant, which the float plant of its firmware refused as outside the range of
    float). A genuinely small angle (1e-6 rad) is kept."""
    from annsym.robots.urdf import _origin

    T = np.eye(4)
    T[:3, :3] = Rotation.from_euler("xyz", (-1.57079632679, 0.0, 3.14159265359)).as_matrix()
    _, R, rpy = _origin(T)
    assert all(a == round(a / (math.pi / 2)) * (math.pi / 2) for a in rpy)
    np.testing.assert_array_equal(R, [[-1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, -1.0, 0.0]])
    T[:3, :3] = Rotation.from_euler("xyz", (1e-6, 0.0, 0.0)).as_matrix()
    assert _origin(T)[2][0] == pytest.approx(1e-6, rel=1e-9)


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"type": "ball"}, "type must be one of"),
        ({"axis": (0.0, 0.0, 2.0)}, "axis must be a unit vector"),
        ({"xyz": (0.0, 0.0)}, "xyz must have 3 entries"),
        ({"rpy": (0.0, math.nan, 0.0)}, "rpy entries must be finite"),
        ({"name": ""}, "name must not be empty"),
    ],
)
def test_chain_joint_validation(change: dict, message: str) -> None:
    """ChainJoint rejects bad fields with a ValueError naming the field."""
    with pytest.raises(ValueError, match=message):
        ChainJoint(**{"name": "j", "type": "revolute", **change})


def test_chain_description_validation(scara: ChainDescription) -> None:
    """ChainDescription rejects inconsistent data with a ValueError naming the field."""
    cases = [
        ({"links": scara.links[:-1]}, "links must have one LinkInertia per joint"),
        ({"drives": scara.drives[:-1]}, "drives must have one JointDrive per actuated joint"),
        ({"joints": tuple(dataclasses.replace(j, type="fixed") for j in scara.joints)}, "no actuated joint"),
        ({"phi_names": ("a", *scara.phi_names[1:])}, "!= phi_names"),
        ({"task_axes": (0, 0)}, "task_axes"),
        ({"joint_ranges": ((0.0, 1.0),)}, "joint_ranges"),
        ({"effort_limits": (1.0,)}, "effort_limits"),
        ({"phi0": tuple(10 * v for v in scara.phi_hi)}, "phi0 must lie in"),
    ]
    for change, message in cases:
        with pytest.raises(ValueError, match=message):
            dataclasses.replace(scara, **change)
    with pytest.raises(ValueError, match="positive semidefinite"):
        LinkInertia(1.0, (0.0, 0.0, 0.0), (0.01, 0.01, 0.01), (0.05, 0.0, 0.0))


# --- errors ----------------------------------------------------------------------------------
def test_tip_is_required_when_the_tree_has_several_leaves() -> None:
    """The error names the file and lists the leaves to choose from."""
    with pytest.raises(
        RobotFileError, match=r"scara\.urdf: the tree below 'world' has 2 leaves \(camera, finger_link\)"
    ):
        chain_from_urdf(SCARA)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"tip": "tool9"}, r"tip link 'tool9' not found; links below 'world': base_link, link1"),
        ({"tip": "link1", "base": "link2"}, r"tip link 'link1' is not below the base 'link2'"),
        ({"tip": "tool0", "base": "nowhere"}, r"base link 'nowhere' not found; links: world, base_link"),
        (
            {"tip": "tool0", "uncertain": ["elbow.origin.w"]},
            r"'elbow.origin.w' is not on the chain; valid: mount.origin.x",
        ),
        ({"tip": "tool0", "uncertain": "quill.origin.y"}, r"'quill.origin.y' \(phi\[0\]\): its box \[0, 0\] is empty"),
        ({"tip": "tool0", "uncertain": "none"}, r"uncertain='none' gives p = 0"),
        ({"tip": "tool0", "uncertain": []}, r"no uncertain parameter \(p = 0\)"),
        ({"tip": "base_link"}, r"has no actuated joint"),
        ({"tip": "tool0", "phi_error": 0.9}, r"phi_error <= phi_margin"),
        ({"tip": "tool0", "task_axes": "xw"}, r"task_axes: 'w'"),
    ],
)
def test_bad_arguments_give_one_clear_line(kwargs: dict, message: str) -> None:
    """Bad tip/base names list the valid links, unknown parameter names the valid ones; a
    RobotFileError (a ValueError) whose text names the file."""
    with pytest.raises(RobotFileError, match=message) as info:
        chain_from_urdf(SCARA, **kwargs)
    assert str(info.value).startswith(str(SCARA)) and "\n" not in str(info.value)
    assert isinstance(info.value, ValueError)


@pytest.mark.parametrize(
    ("body", "message"),
    [
        (link("base") + link("l1") + joint("j1", "floating", "base", "l1"), r"joint 'j1' on the chain is 'floating'"),
        (link("base") + link("l1") + joint("j1", "planar", "base", "l1"), r"joint 'j1' on the chain is 'planar'"),
        (
            TWO_LINK.replace('<origin xyz="0.4 0 0.1"/>', '<origin xyz="0.4 0 0.1"/><mimic joint="j1"/>'),
            r"joint 'j2' on the chain mimics 'j1': unsupported",
        ),
        (link("base") + link("l1") + joint("j1", "fixed", "base", "l1"), r"has no actuated joint"),
        (link("a") + link("b"), r"2 root links \(a, b\); choose the base link"),
        (link("base") + joint("j1", "revolute", "base", "ghost"), r"refers to the unknown link 'ghost'"),
        (
            link("base")
            + link("l1")
            + joint("j1", "prismatic", "base", "l1").replace(
                '<limit lower="-1" upper="1" effort="10" velocity="2"/>', ""
            ),
            r"prismatic joint 'j1' needs <limit lower upper>",
        ),
    ],
)
def test_unsupported_trees_are_refused(tmp_path: Path, body: str, message: str) -> None:
    """Floating/planar or mimic joints on the chain, chains without an actuated joint, forests,
    dangling joints and prismatic joints without limits are refused, naming the joint."""
    path = write_urdf(tmp_path, body)
    with pytest.raises(RobotFileError, match=message) as info:
        chain_from_urdf(path)
    assert str(info.value).startswith(str(path))


def test_missing_and_broken_files(tmp_path: Path) -> None:
    """A missing file and a file that is not XML are one-line errors naming the file."""
    with pytest.raises(RobotFileError, match=r"missing\.urdf: no such file"):
        chain_from_urdf(tmp_path / "missing.urdf")
    broken = tmp_path / "broken.urdf"
    broken.write_text("<robot name='x'><link name='a'></robot", encoding="utf-8")
    with pytest.raises(RobotFileError, match=r"broken\.urdf: not well-formed XML"):
        chain_from_urdf(broken)


def _bad_body(name: str) -> str:
    """A link whose principal moments break the triangle inequality (0.001 + 0.001 < 0.01)."""
    return (
        f'<link name="{name}"><inertial><mass value="0.5"/>'
        '<inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.01"/></inertial></link>'
    )


def test_only_bodies_that_move_with_the_chain_are_checked(tmp_path: Path) -> None:
    """A non-rigid-body inertia (triangle inequality broken) is refused, naming the link, when the
    body moves with the chain (here fixed to l2); the same body fixed to the base, on a branch
    beside the arm (PR2's head sensor mount beside its arm), is not part of the model and does
    not stop the arm from loading."""
    mount = '<joint name="m" type="fixed"><parent link="{p}"/><child link="{c}"/><origin xyz="0 0 0.1"/></joint>'
    on_base = TWO_LINK + _bad_body("sensor") + mount.format(p="base", c="sensor")
    desc = chain_from_urdf(write_urdf(tmp_path, on_base), tip="l2", task_axes="xz")
    assert [j.name for j in desc.joints] == ["j1", "j2"]
    on_arm = TWO_LINK + _bad_body("sensor") + mount.format(p="l2", c="sensor")
    with pytest.raises(RobotFileError, match=r"link 'sensor'.*triangle inequality"):
        chain_from_urdf(write_urdf(tmp_path, on_arm, "arm2.urdf"), tip="l2", task_axes="xz")
