"""``load_robot``: a robot model from a built-in name, a robot data file or a URDF.

- ``"puma560"``, ``"planar2"``: the built-in models, exactly as
  :func:`annsym.robot.Puma560` / :func:`annsym.robot.Planar2Link` build them;
- ``*.toml``: a Denavit–Hartenberg robot data file (:mod:`annsym.robots.robot_file`);
- ``*.urdf``: a serial chain cut out of a URDF tree (:mod:`annsym.robots.urdf`).

Defaults of a loaded robot (named constants of :mod:`annsym.robots.common`, re-exported
here): initial estimate φ̂(0) = (1 − PHI_ERROR) φ_true with PHI_ERROR = 0.2; box
[φ⁻, φ⁺] = φ_true ∓ PHI_MARGIN |φ_true| with PHI_MARGIN = 0.5; gravity GRAVITY = 9.81 m/s²
along −z of the base frame; task axes x, y, z of the base frame (m = 3).
"""

from __future__ import annotations

import dataclasses
import math
import numbers
import os
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

from annsym.robots.common import GRAVITY, PHI_ERROR, PHI_MARGIN, ArmDescription, RobotFileError, parse_task_axes
from annsym.robots.planar2 import PLANAR2
from annsym.robots.planar3 import PLANAR3
from annsym.robots.puma560 import PUMA560
from annsym.robots.robot_file import dh_from_file
from annsym.robots.urdf import chain_from_urdf

if TYPE_CHECKING:
    from annsym.dynamics import FrictionModel
    from annsym.robot import RobotModel

__all__ = [
    "BUILTIN_ROBOTS",
    "GRAVITY",
    "PHI_ERROR",
    "PHI_MARGIN",
    "RobotFileError",
    "load_description",
    "load_robot",
]

#: built-in robots by name
BUILTIN_ROBOTS: dict[str, ArmDescription] = {"puma560": PUMA560, "planar2": PLANAR2, "planar3": PLANAR3}


def _is_number(value: object) -> bool:
    return isinstance(value, numbers.Real) and not isinstance(value, bool) and math.isfinite(value)


def check_load_arguments(
    source: object,
    *,
    tip: object = None,
    base: object = None,
    uncertain: object = "auto",
    phi_error: object = PHI_ERROR,
    phi_margin: object = PHI_MARGIN,
) -> None:
    """The arguments of :func:`load_robot` have the documented types: ``source`` a non-empty
    name or path, ``tip``/``base`` None or a link name, ``uncertain`` a string or a list of
    strings, ``phi_error``/``phi_margin`` finite numbers. RobotFileError naming the argument."""
    if not isinstance(source, str | os.PathLike) or not str(source):
        raise RobotFileError(
            f"source: must be a built-in robot name ({', '.join(BUILTIN_ROBOTS)}) or the path of a .urdf/.toml "
            f"file, got {source!r}"
        )
    for label, value in (("tip", tip), ("base", base)):
        if value is not None and (not isinstance(value, str) or not value):
            raise RobotFileError(f"{label}: must be a link name (a non-empty string) or None, got {value!r}")
    is_names = isinstance(uncertain, list | tuple) and all(isinstance(u, str) for u in uncertain)
    if not isinstance(uncertain, str) and not is_names:
        raise RobotFileError(
            f"uncertain: must be 'auto', 'all', a comma-separated string or a list of names "
            f"'<joint>.origin.<x|y|z>', got {uncertain!r}"
        )
    for label, value in (("phi_error", phi_error), ("phi_margin", phi_margin)):
        if not _is_number(value):
            raise RobotFileError(f"{label}: must be a finite number, got {value!r}")


def load_description(
    source: str | Path,
    *,
    tip: str | None = None,
    base: str | None = None,
    uncertain: str | Sequence[str] = "auto",
    phi_error: float = PHI_ERROR,
    phi_margin: float = PHI_MARGIN,
    task_axes: str | Sequence[int | str] | None = None,
) -> ArmDescription:
    """The robot description of ``source``; arguments as :func:`load_robot`."""
    check_load_arguments(source, tip=tip, base=base, uncertain=uncertain, phi_error=phi_error, phi_margin=phi_margin)
    if task_axes is not None and not isinstance(task_axes, str | list | tuple):
        raise RobotFileError(f"task_axes: must be letters such as 'xyz' or a list of indices, got {task_axes!r}")
    urdf_only = {"tip": tip, "base": base, "uncertain": None if uncertain == "auto" else uncertain}
    given = [key for key, value in urdf_only.items() if value is not None]
    if isinstance(source, str) and source in BUILTIN_ROBOTS:
        if given or task_axes is not None:
            raise RobotFileError(f"{source}: a built-in robot takes no {', '.join(given) or 'task_axes'}")
        return BUILTIN_ROBOTS[source]
    path = Path(source)
    suffix = path.suffix.lower()
    if suffix == ".urdf":
        return chain_from_urdf(
            path,
            tip=tip,
            base=base,
            uncertain=uncertain,
            phi_error=phi_error,
            phi_margin=phi_margin,
            task_axes=task_axes,
        )
    if suffix == ".toml":
        if given:
            raise RobotFileError(f"{path}: {', '.join(given)} apply to URDF files only (a data file names its own)")
        desc = dh_from_file(path, phi_error=phi_error, phi_margin=phi_margin)
        if task_axes is not None:
            try:
                desc = dataclasses.replace(desc, task_axes=parse_task_axes(task_axes), task_axes_rule="")
            except ValueError as exc:
                raise RobotFileError(f"{path}: task_axes: {exc}") from exc
        return desc
    if path.is_file():
        raise RobotFileError(f"{path}: unknown robot file type {suffix!r}; use .urdf or .toml")
    raise RobotFileError(f"{source}: neither a built-in robot ({', '.join(BUILTIN_ROBOTS)}) nor a .urdf/.toml file")


def load_robot(
    source: str | Path,
    *,
    tip: str | None = None,
    base: str | None = None,
    uncertain: str | Sequence[str] = "auto",
    friction: FrictionModel | None = None,
    phi_error: float = PHI_ERROR,
    phi_margin: float = PHI_MARGIN,
    task_axes: str | Sequence[int | str] | None = None,
) -> RobotModel:
    """The :class:`~annsym.robot.RobotModel` of a built-in name, a ``.toml`` or a ``.urdf`` file.

    URDF only: ``base`` (default the root link) and ``tip`` (required when the tree below
    the base has several leaves) cut the chain; ``uncertain`` names the uncertain
    parameters ``"<joint>.origin.<x|y|z>"`` (a list or one comma-separated string), or is
    ``"auto"`` (the non-zero translation components the Jacobian depends on), ``"all"``
    (every non-zero component) — ``"none"`` is refused, the controller needs p >= 1.
    Files: ``phi_error`` (PHI_ERROR = 0.2) and ``phi_margin`` (PHI_MARGIN = 0.5) give the
    defaults φ̂(0) = (1 − phi_error) φ_true and box φ_true ∓ phi_margin |φ_true|;
    ``task_axes`` ("xyz", "xy", or indices) overrides the task axes (default x, y, z; for a
    URDF chain whose joint axes are all parallel, the plane it moves in).
    ``friction``: the plant's friction model (default :class:`~annsym.dynamics.FrictionModel`).

    Errors: :class:`RobotFileError` (a ``ValueError``), one line naming the file and key.
    """
    from annsym.dynamics import FrictionModel
    from annsym.robot import RobotModel  # here: annsym.robot imports this package

    if friction is not None and not isinstance(friction, FrictionModel):
        raise RobotFileError(f"friction: must be a FrictionModel or None, got {friction!r}")

    desc = load_description(
        source,
        tip=tip,
        base=base,
        uncertain=uncertain,
        phi_error=phi_error,
        phi_margin=phi_margin,
        task_axes=task_axes,
    )
    return RobotModel(desc, friction)
