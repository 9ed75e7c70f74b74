"""Robot data: one module per robot, each building a :class:`RobotDescription`."""

from annsym.robots.description import DHLink, JointDrive, LinkInertia, RobotDescription
from annsym.robots.planar2 import PLANAR2
from annsym.robots.puma560 import PUMA560

__all__ = ["PLANAR2", "PUMA560", "DHLink", "JointDrive", "LinkInertia", "RobotDescription"]
