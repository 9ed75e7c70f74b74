"""The URDF arms of the test suite: example-robot-data's (skipped where it is not installed) and
our own, each with its tip link."""

from __future__ import annotations

import importlib.metadata
from pathlib import Path

import pytest

DATA = Path(__file__).resolve().parent / "data" / "robots"

#: arm -> (URDF path inside example-robot-data's robots/ folder, or ours; tip link)
ARMS = {
    "ur5": ("ur_description/urdf/ur5_robot.urdf", "tool0"),
    "panda": ("panda_description/urdf/panda.urdf", "panda_hand_tcp"),
    "kinova": ("kinova_description/robots/kinova.urdf", "j2s6s200_end_effector"),
    "z1": ("z1_description/urdf/z1.urdf", "gripperStator"),
    "scara": (str(DATA / "scara.urdf"), "tool0"),
}


def urdf_path(arm: str) -> Path:
    """The URDF of ``arm``: ours, or one of example-robot-data (skip if not installed)."""
    rel = ARMS[arm][0]
    if Path(rel).is_absolute():
        return Path(rel)
    try:
        dist = importlib.metadata.distribution("example-robot-data")
    except importlib.metadata.PackageNotFoundError:
        pytest.skip("example-robot-data is not installed (pip install example-robot-data)")
    return Path(str(dist.locate_file("cmeel.prefix/share/example-robot-data/robots"))) / rel
