"""annsym — symbolic model and C code generator for an adaptive neural-network
task-space tracking controller of robot manipulators (PUMA 560 first, any serial arm).

The names a user needs: :class:`Scenario` (the one input of every command),
:func:`load_robot` (a built-in robot, a robot data file or a URDF), :class:`ControllerParams`,
the trajectories (:class:`Line`, :class:`Circle`, :class:`BackAndForthLine`,
:func:`read_trajectory_csv`) and the robot model :class:`RobotModel`.
"""

from annsym.dynamics import FrictionModel
from annsym.params import ControllerParams, ParameterError
from annsym.robot import Planar2Link, Puma560, RobotModel
from annsym.robots import load_robot
from annsym.scenario import Scenario, ScenarioError
from annsym.trajectory import BackAndForthLine, Circle, Line, SampledTrajectory, read_trajectory_csv

__all__ = [
    "BackAndForthLine",
    "Circle",
    "ControllerParams",
    "FrictionModel",
    "Line",
    "ParameterError",
    "Planar2Link",
    "Puma560",
    "RobotModel",
    "SampledTrajectory",
    "Scenario",
    "ScenarioError",
    "load_robot",
    "read_trajectory_csv",
]
__version__ = "0.1.0"
