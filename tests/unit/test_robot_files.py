"""Robot data files (DH robots in TOML) and ``load_robot``: what loads, and the errors.

``tests/data/robots/puma560.toml`` is the built-in PUMA 560 written as a data file (it must
load to exactly the built-in description); ``scara_dh.toml`` is an RRPR SCARA with a
prismatic joint. The error cases are small edits of the SCARA file.
"""

from __future__ import annotations

import dataclasses
import math
import re
from pathlib import Path

import numpy as np
import pytest

from annsym.robot import Planar2Link, Puma560
from annsym.robots import (
    PLANAR2,
    PUMA560,
    DHLink,
    RobotDescription,
    RobotFileError,
    load_description,
    load_robot,
)
from annsym.robots.common import PHI_ERROR, PHI_MARGIN
from annsym.robots.robot_file import dh_from_file

DATA = Path(__file__).resolve().parents[1] / "data" / "robots"
SCARA_DH = DATA / "scara_dh.toml"


def test_puma_data_file_is_the_builtin_description() -> None:
    """The data format describes a DH robot completely: the PUMA 560 of SPEC §1–2 written as
    a file (locked wrist rows, signed gear ratios, explicit φ boxes) equals PUMA560."""
    assert dh_from_file(DATA / "puma560.toml") == PUMA560


def test_builtin_names_give_todays_models() -> None:
    """``load_robot("puma560")`` / ``("planar2")`` are Puma560() / Planar2Link(): the same
    descriptions, hence the same Functions (x(0) of SPEC §1 as a spot check)."""
    assert load_robot("puma560").description is Puma560().description is PUMA560
    assert load_robot("planar2").description is Planar2Link().description is PLANAR2
    x0 = np.array(load_robot("puma560").fk(np.zeros(3), PUMA560.phi_true)).ravel()
    np.testing.assert_allclose(x0, (0.4521, -0.15005, 0.4318), rtol=0, atol=1e-12)


def test_scara_file_loads_with_its_prismatic_joint() -> None:
    """Every key of scara_dh.toml lands in the description: joint types and names, the
    prismatic offset, products of inertia, drives, limits, φ with explicit and default box
    (φ̂(0) = (1 − PHI_ERROR) φ, φ ∓ PHI_MARGIN |φ|)."""
    desc = dh_from_file(SCARA_DH)
    assert isinstance(desc, RobotDescription)
    assert [row.joint for row in desc.dh] == ["revolute", "revolute", "prismatic", "revolute"]
    assert desc.dh[2] == DHLink(d=0.02, joint="prismatic")
    assert desc.dh[1] == DHLink(a="a2", alpha=math.pi)
    assert desc.joint_names == ("shoulder", "elbow", "quill", "wrist")
    assert desc.links[1].products == (-0.00953157, 0.00186173, 7.3569e-05)
    assert desc.links[0].products == (0.0, 0.0, 0.0)
    assert desc.drives[2].gear_ratio == 400.0 and desc.drives[3].coulomb_pos == 0.0
    assert desc.joint_ranges[2] == (0.0, 0.2)
    assert desc.effort_limits == (60.0, 30.0, 200.0, 8.0) and desc.velocity_limits == (3.0, 4.0, 0.5, 6.0)
    assert desc.phi_names == ("a1", "a2", "a4")
    assert (desc.phi_lo[0], desc.phi_hi[0], desc.phi0[0]) == (0.25, 0.40, 0.30)
    assert desc.phi0[1] == pytest.approx((1 - PHI_ERROR) * 0.275)
    assert (desc.phi_lo[1], desc.phi_hi[1]) == pytest.approx((0.275 * (1 - PHI_MARGIN), 0.275 * (1 + PHI_MARGIN)))
    assert load_robot(SCARA_DH).n == 4


def test_defaults_of_a_minimal_file(tmp_path: Path) -> None:
    """Only name, links (mass, com, inertia) and φ are required; the rest has defaults:
    all links actuated, revolute, joints "joint<i>", no drives, no limits, gravity 9.81 m/s²
    along −z, task axes x y z — here x y: three revolute rows with twist 0 are a planar arm
    (annsym.robots.description.planar_dh_task_axes)."""
    path = tmp_path / "min.toml"
    path.write_text(
        'name = "m"\n'
        + '[[link]]\na = "l1"\nmass = 1.0\ncom = [0, 0, 0]\ninertia = [0.1, 0.1, 0.1]\n' * 3
        + "[phi.l1]\ntrue = 0.5\n",
        encoding="utf-8",
    )
    desc = dh_from_file(path)
    assert (desc.n, desc.joint_names, desc.task_axes, desc.gravity) == (
        3,
        ("joint1", "joint2", "joint3"),
        (0, 1),
        (0.0, 0.0, -9.81),
    )
    assert desc.joint_ranges == () and desc.effort_limits == () and desc.drives[0].gear_ratio == 1.0
    assert load_description(path, task_axes="xy").task_axes == (0, 1)


EDITS = [
    # (text to replace, replacement, expected message after "scara_dh.toml: ")
    ('name = "shoulder"\n', 'name = "shoulder"\nlenght = 1.0\n', r"link\[1\]\.lenght: unknown key"),
    (
        'joint = "prismatic"\nd = 0.02',
        'joint = "prismatic"\nd = "d3"',
        r"link\[3\]\.d: a prismatic joint needs a numeric offset",
    ),
    ('joint = "prismatic"', 'joint = "helical"', r"link\[3\]\.joint: must be one of revolute, prismatic"),
    ("mass = 4.2", "mass = -4.2", r"link\[1\]: LinkInertia: mass must be a finite number >= 0 \[kg\], got -4.2"),
    ("mass = 4.2", 'mass = "heavy"', r"link\[1\]\.mass: must be a finite number"),
    ("com = [-0.16, 0.005, 0.02]", "com = [-0.16, 0.005]", r"link\[1\]\.com: must be a list of 3 numbers"),
    ("products = [-0.00953157,", "products = [-0.9,", r"link\[2\]: .*positive semidefinite"),
    ("range = [-2.6, 2.6]\n", "", r"link: range: give it for every actuated link or for none \(3 of 4\)"),
    ("[phi.a4]\ntrue = 0.05\nlo = 0.0\nhi = 0.1\n", "", r"phi: the links use the parameter 'a4'"),
    ("[phi.a2]\n", "[phi.zz]\ntrue = 1.0\n[phi.a2]\n", r"phi\.zz: no link uses this parameter"),
    ("initial = 0.30", "initial = 0.50", r"\(robot\): scara_dh: phi0 must lie in \[phi_lo, phi_hi\]"),
    ("gear_ratio = 80.0", "gear = 80.0", r"link\[1\]\.drive\.gear: unknown key"),
    ("coulomb_pos = 0.012", "coulomb_pos = -0.012", r"link\[1\]\.drive: JointDrive: coulomb_pos must be >= 0"),
    ('task_axes = "xyz"', 'task_axes = "xyzw"', r"task_axes: task_axes: 'w' is not one of"),
    ('name = "scara_dh"', 'name = "scara_dh"\nn_actuated = 7', r"n_actuated: must be an integer in 1\.\.4"),
    ('name = "scara_dh"', "", r"name: must be a non-empty string"),
    ("alpha = 3.141592653589793", "alpha = [3.14", r"not valid TOML"),
]


@pytest.mark.parametrize(("old", "new", "message"), EDITS, ids=[e[2][:30] for e in EDITS])
def test_bad_data_files_name_the_file_and_key(tmp_path: Path, old: str, new: str, message: str) -> None:
    """Each broken edit of scara_dh.toml is one line: ``<file>: <key>: <problem>``, a
    RobotFileError (a ValueError)."""
    text = SCARA_DH.read_text(encoding="utf-8")
    assert old in text
    path = tmp_path / "scara_dh.toml"
    path.write_text(text.replace(old, new, 1), encoding="utf-8")
    with pytest.raises(RobotFileError) as info:
        load_robot(path)
    assert isinstance(info.value, ValueError)
    text = str(info.value)
    assert text.startswith(f"{path}: ") and "\n" not in text
    assert re.search(message, text), text


@pytest.mark.parametrize(
    ("source", "kwargs", "message"),
    [
        ("puma999", {}, r"puma999: neither a built-in robot \(puma560, planar2, planar3\) nor a \.urdf/\.toml file"),
        ("missing.urdf", {}, r"missing\.urdf: no such file"),
        ("missing.toml", {}, r"missing\.toml: no such file"),
        ("puma560", {"tip": "link6"}, r"puma560: a built-in robot takes no tip"),
        (str(SCARA_DH), {"uncertain": "a1"}, r"uncertain apply to URDF files only"),
        (str(DATA / "scara.urdf"), {"tip": "tool0", "uncertain": "none"}, r"p = 0"),
    ],
)
def test_load_robot_errors(source: str, kwargs: dict, message: str) -> None:
    """Unknown names, missing files and URDF-only options elsewhere are one-line errors."""
    with pytest.raises(RobotFileError, match=message):
        load_robot(source, **kwargs)


def test_unknown_file_type(tmp_path: Path) -> None:
    """An existing file of another type is refused, naming the accepted ones."""
    path = tmp_path / "arm.sdf"
    path.write_text("<sdf/>", encoding="utf-8")
    with pytest.raises(RobotFileError, match=r"unknown robot file type '\.sdf'; use \.urdf or \.toml"):
        load_robot(path)


def test_dh_rows_and_descriptions_validate_their_fields() -> None:
    """DHLink: joint type, prismatic d numeric; RobotDescription: default joint names, limits."""
    with pytest.raises(ValueError, match=r"DHLink\.joint must be one of"):
        DHLink(joint="ball")
    with pytest.raises(ValueError, match=r"DHLink\.d: a prismatic joint needs a numeric offset"):
        DHLink(d="d3", joint="prismatic")
    assert PUMA560.joint_names == ("joint1", "joint2", "joint3")
    assert PUMA560.effort_limits == (97.6, 186.4, 89.4) and PUMA560.velocity_limits == ()
    with pytest.raises(ValueError, match="joint_names must be 3 distinct names"):
        dataclasses.replace(PUMA560, joint_names=("a", "a", "b"))
    with pytest.raises(ValueError, match="effort_limits must be > 0"):
        dataclasses.replace(PUMA560, effort_limits=(1.0, 0.0, 1.0))
