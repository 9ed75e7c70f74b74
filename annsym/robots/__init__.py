"""Robot data: one module per robot, each building a :class:`RobotDescription`."""

from annsym.robots.description import DHLink, JointDrive, LinkInertia, RobotDescription
from annsym.robots.planar2 import PLANAR2
from annsym.robots.planar3 import PLANAR3
from annsym.robots.puma560 import PUMA560

#: the robot of the paper, the default of every command
DEFAULT_ROBOT = PUMA560

__all__ = ["DEFAULT_ROBOT", "PLANAR2", "PLANAR3", "PUMA560", "DHLink", "JointDrive", "LinkInertia", "RobotDescription"]
