"""annsym — symbolic model and C code generator for an adaptive neural-network
task-space tracking controller of robot manipulators (PUMA 560 first)."""

from annsym.dynamics import FrictionModel
from annsym.robot import Planar2Link, Puma560, RobotModel

__all__ = ["FrictionModel", "Planar2Link", "Puma560", "RobotModel"]
__version__ = "0.1.0"
