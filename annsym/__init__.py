"""annsym — symbolic model and C code generator for an adaptive neural-network
task-space tracking controller of robot manipulators (PUMA 560 first, any serial arm).

The names a user needs: :class:`Scenario` (the one input of every command),
:func:`load_robot` (a built-in robot, a robot data file or a URDF), :class:`ControllerParams`,
the trajectories (:class:`Line`, :class:`Circle`, :class:`BackAndForthLine`,
:func:`read_trajectory_csv`) and the robot model :class:`RobotModel`; and to run them
:func:`simulate` with a :class:`SimulationConfig` (returns a :class:`SimulationResult`,
:func:`summary` its figures of merit) and :func:`generate` (the C tree of a scenario).

``simulate``, ``SimulationConfig``, ``SimulationResult``, ``SimulationDivergedError`` and
``summary`` live in :mod:`sim` and are imported on first use, so ``import annsym`` loads the
mathematics only (no compiler tool chain, no matplotlib)::

    import annsym
    result = annsym.simulate(annsym.Scenario(), annsym.SimulationConfig(mode="sampled"))
    print(annsym.summary(result)["max_abs_e1_after_1s"])  # [m]
"""

from __future__ import annotations

import importlib
from pathlib import Path
from typing import Any

from annsym.dynamics import FrictionModel
from annsym.params import ControllerParams, ParameterError
from annsym.robot import Planar2Link, Puma560, RobotModel
from annsym.robots import load_robot
from annsym.scenario import Scenario, ScenarioError
from annsym.sensing import SensingModel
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
    "ScenarioWarning",
    "SensingModel",
    "SimulationConfig",
    "SimulationDivergedError",
    "SimulationResult",
    "generate",
    "load_robot",
    "read_trajectory_csv",
    "simulate",
    "summary",
]
__version__ = "0.1.0"

#: names imported on first use: name -> module
_LAZY = {
    "simulate": "sim.simulate",
    "SimulationConfig": "sim.simulate",
    "SimulationResult": "sim.simulate",
    "SimulationDivergedError": "sim.simulate",
    "ScenarioWarning": "sim.simulate",
    "summary": "sim.outputs",
}


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        value = getattr(importlib.import_module(_LAZY[name]), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'annsym' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_LAZY))


def generate(out_dir: str | Path, scenario: Scenario | None = None, *, force: bool = False) -> dict[str, Any]:
    """Write the generated C tree of ``scenario`` (None: the paper's Section 5) into ``out_dir``
    (created; the committed tree is ``generated_c/``): the double and float builds of the
    controller step (speed and size variants), the host example and its build files, with a
    ``manifest.json``. Returns the manifest (dict: the sizes, the Functions, the CasADi version,
    ``content_hash``). Takes seconds for the PUMA, longer for larger arms (see the README).

    ``out_dir`` must be new, empty or a folder annsym wrote (its ``.annsym-output`` marker);
    another is refused (ValueError) unless ``force``, which writes the tree's files into it and
    leaves every other file alone. Only files an earlier generation listed are ever removed."""
    from codegen.generator import generate_tree

    return generate_tree(Path(out_dir), scenario=scenario, force=force)
