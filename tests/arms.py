"""The arms of the test suite, in one table: example-robot-data's serial arms (skipped where it is
not installed), our own robot files and the built-in robots, each with what the scenario options
need (``--robot``, ``--tip``, ``--base``, ``--task-axes``).

:data:`ORACLE_ARMS` names the URDF arms that the model tests compare with Pinocchio and MuJoCo;
the zoo (:mod:`tests.zoo.runner`) takes every arm of :data:`ARMS` through every command.
"""

from __future__ import annotations

import importlib.metadata
from pathlib import Path
from typing import NamedTuple

import pytest

DATA = Path(__file__).resolve().parent / "data" / "robots"


class Arm(NamedTuple):
    """One arm: its source and the chain and task options (``None``: the command's default).

    ``source`` is a built-in robot name (``puma560``), one of our files (an absolute path) or a
    URDF path inside example-robot-data's ``robots/`` folder (relative)."""

    source: str
    tip: str | None = None
    base: str | None = None
    task_axes: str | None = None


#: arm -> where it comes from and how its chain is cut. example-robot-data's paths are relative
#: to its robots/ folder; arms of a larger robot are cut at a named base.
ARMS: dict[str, Arm] = {
    # built-in robots and our own files
    "puma560": Arm("puma560"),
    "planar2": Arm("planar2"),
    "planar3": Arm("planar3"),
    "puma560_dh": Arm(str(DATA / "puma560.toml")),
    "scara_dh": Arm(str(DATA / "scara_dh.toml")),
    "scara": Arm(str(DATA / "scara.urdf"), "tool0"),
    # example-robot-data: arms
    "ur3": Arm("ur_description/urdf/ur3_robot.urdf", "tool0"),
    "ur5": Arm("ur_description/urdf/ur5_robot.urdf", "tool0"),
    "ur10": Arm("ur_description/urdf/ur10_robot.urdf", "tool0"),
    "panda": Arm("panda_description/urdf/panda.urdf", "panda_hand_tcp"),
    "kinova": Arm("kinova_description/robots/kinova.urdf", "j2s6s200_end_effector"),
    "z1": Arm("z1_description/urdf/z1.urdf", "gripperStator"),
    "xarm7": Arm("xarm_description/urdf/xarm7.urdf", "link_eef"),
    "so101": Arm("so_arm_description/urdf/so101.urdf", "gripper_frame_link"),
    "finger_edu": Arm("finger_edu_description/robots/finger_edu.urdf", "finger_tip_link"),
    # example-robot-data: the arm of a larger robot, from a named base
    "tiago": Arm("tiago_description/robots/tiago.urdf", "arm_tool_link", "torso_lift_link"),
    "pr2_left": Arm("pr2_description/urdf/pr2.urdf", "l_gripper_tool_frame", "torso_lift_link"),
    "baxter_left": Arm("baxter_description/urdf/baxter.urdf", "left_gripper", "torso"),
    "talos_left": Arm("talos_data/robots/talos_reduced.urdf", "wrist_left_ft_tool_link", "torso_2_link"),
    "romeo_left": Arm("romeo_description/urdf/romeo.urdf", "l_gripper", "torso"),
    # example-robot-data: planar arms (every joint axis parallel), with their plane's task axes
    # (double_pendulum.urdf ends at link2, whose origin lies on joint2's axis: joint2 would not
    # move the tip; the _simple variant carries the tip link3 at the end of link 2)
    "double_pendulum": Arm("double_pendulum_description/urdf/double_pendulum_simple.urdf", "link3", task_axes="yz"),
    "twodof": Arm("asr_twodof_description/urdf/TwoDofs.urdf", "Tip", task_axes="xy"),
}

#: the URDF arms whose model is compared with Pinocchio's and MuJoCo's
ORACLE_ARMS: tuple[str, ...] = ("ur5", "panda", "kinova", "z1", "scara")


def erd_robots() -> Path | None:
    """example-robot-data's robots/ folder, or None where it is not installed."""
    try:
        dist = importlib.metadata.distribution("example-robot-data")
    except importlib.metadata.PackageNotFoundError:
        return None
    return Path(str(dist.locate_file("cmeel.prefix/share/example-robot-data/robots")))


def is_erd(arm: str) -> bool:
    """Whether ``arm`` comes from example-robot-data (a relative file path)."""
    source = ARMS[arm].source
    return Path(source).suffix != "" and not Path(source).is_absolute()


def robot_source(arm: str) -> str | None:
    """The ``--robot`` argument of ``arm``: a built-in name or a file path (None: the file is in
    example-robot-data, which is not installed)."""
    source = ARMS[arm].source
    if not is_erd(arm):
        return source
    root = erd_robots()
    return None if root is None else str(root / source)


def urdf_path(arm: str) -> Path:
    """The URDF (or robot file) of ``arm``: ours, or one of example-robot-data (skip if not
    installed)."""
    source = robot_source(arm)
    if source is None:
        pytest.skip("example-robot-data is not installed (pip install example-robot-data)")
    return Path(source)
