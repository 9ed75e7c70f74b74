"""Robot data: built-in robots (one module each), the description types, and the loaders.

Descriptions: :class:`RobotDescription` (a DH table) and :class:`ChainDescription` (a
serial chain of URDF-style joints); both offer :class:`~annsym.robots.common.ArmDescription`.
:func:`load_robot` builds a model from a built-in name, a robot data file or a URDF.
"""

from annsym.robots.chain import ChainDescription, ChainJoint
from annsym.robots.common import ArmDescription, RobotFileError
from annsym.robots.description import DHLink, JointDrive, LinkInertia, RobotDescription
from annsym.robots.loader import BUILTIN_ROBOTS, load_description, load_robot
from annsym.robots.planar2 import PLANAR2
from annsym.robots.planar3 import PLANAR3
from annsym.robots.puma560 import PUMA560

#: the robot of the paper, the default of every command
DEFAULT_ROBOT = PUMA560

__all__ = [
    "BUILTIN_ROBOTS",
    "DEFAULT_ROBOT",
    "PLANAR2",
    "PLANAR3",
    "PUMA560",
    "ArmDescription",
    "ChainDescription",
    "ChainJoint",
    "DHLink",
    "JointDrive",
    "LinkInertia",
    "RobotDescription",
    "RobotFileError",
    "load_description",
    "load_robot",
]
