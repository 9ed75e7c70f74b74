"""A robot data file: a Denavit–Hartenberg robot, completely, in TOML.

Format (units: m, rad, kg, kg m², N m, N m s/rad; ``#`` comments)::

    name = "scara"                 # required
    reference = "where the data come from"
    task_axes = "xyz"              # tip-position axes of the base frame (default "xyz"; "xy"
                                   # for a planar arm: revolute joints, every twist 0 or π)
    gravity = [0.0, 0.0, -9.81]    # [m/s²] in the base frame (default)
    n_actuated = 4                 # joints that move (default: every link); the rest are
                                   # locked at q = 0 and ride on the last actuated link

    [[link]]                       # one table per DH row, base to tip:
    name = "shoulder"              #   joint name (default "joint<i>")
    joint = "revolute"             #   or "prismatic": then d_i = q_i + d, θ_i = theta_offset
    d = 0.0                        #   [m] a number, or the name of an uncertain parameter
    a = "l1"                       #   [m] likewise
    alpha = 0.0                    #   [rad]
    theta_offset = 0.0             #   [rad]
    range = [-2.6, 2.6]            #   joint range [rad] or [m] (all actuated links or none)
    effort = 40.0                  #   effort limit [N m] or [N] (all actuated links or none)
    velocity = 3.0                 #   velocity limit [rad/s] or [m/s] (likewise)
    mass = 4.0                     #   [kg]
    com = [-0.2, 0.0, 0.05]        #   centre of mass in the link's DH frame [m]
    inertia = [0.01, 0.06, 0.06]   #   Ixx, Iyy, Izz about the centre of mass [kg m²]
    products = [0.0, 0.0, 0.0]     #   Ixy, Ixz, Iyz (default 0: principal axes)
    published = "..."              #   only for published data whose inertia breaks the
                                   #   triangle inequality A + B >= C: the source, to keep
                                   #   it as is (else such an inertia is refused)
    [link.drive]                   #   actuated links only; every key optional:
    motor_inertia = 1e-4           #   Jm [kg m²], motor side     (default 0)
    gear_ratio = 50.0              #   G [-], signed              (default 1)
    viscous = 1e-3                 #   B [N m s/rad], motor side  (default 0)
    coulomb_pos = 0.1              #   Tc+ [N m] >= 0             (default 0)
    coulomb_neg = -0.1             #   Tc- [N m] <= 0             (default 0)

    [phi.l1]                       # one table per uncertain parameter, in the order of φ_J:
    true = 0.35                    #   true value [m]
    lo = 0.2                       #   box (default true ∓ phi_margin·|true|)
    hi = 0.5
    initial = 0.3                  #   φ̂(0) (default (1 − phi_error)·true)

Every key is checked: an unknown key, a wrong type or a value out of range is a
:class:`~annsym.robots.common.RobotFileError` naming the file and the key, e.g.
``scara.toml: link[3].d: a prismatic joint needs a numeric offset d``.
"""

from __future__ import annotations

import math
import tomllib
from pathlib import Path
from typing import Any, NoReturn

from annsym.robots.common import GRAVITY, PHI_ERROR, PHI_MARGIN, RobotFileError, parse_task_axes
from annsym.robots.description import (
    DH_JOINT_TYPES,
    DHLink,
    JointDrive,
    LinkInertia,
    RobotDescription,
    planar_dh_task_axes,
)

TOP_KEYS = {"name", "reference", "task_axes", "gravity", "n_actuated", "link", "phi"}
LINK_KEYS = {
    "name",
    "joint",
    "d",
    "a",
    "alpha",
    "theta_offset",
    "range",
    "effort",
    "velocity",
    "mass",
    "com",
    "inertia",
    "products",
    "published",
    "drive",
}
DRIVE_KEYS = {"motor_inertia", "gear_ratio", "viscous", "coulomb_pos", "coulomb_neg"}
PHI_KEYS = {"true", "lo", "hi", "initial"}


class _Reader:
    """Typed access to one TOML table, errors naming the file and the dotted key."""

    def __init__(self, path: Path, table: dict[str, Any], prefix: str, allowed: set[str]) -> None:
        self.path, self.table, self.prefix = path, table, prefix
        unknown = sorted(set(table) - allowed)
        if unknown:
            self.fail(unknown[0], f"unknown key; allowed: {', '.join(sorted(allowed))}")

    def key(self, key: str) -> str:
        return f"{self.prefix}{key}"

    def fail(self, key: str, message: str) -> NoReturn:
        raise RobotFileError(f"{self.path}: {self.key(key)}: {message}")

    def number(self, key: str, default: float | None = None) -> float:
        value = self.table.get(key, default)
        if value is None:
            self.fail(key, "missing (a number)")
        if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
            self.fail(key, f"must be a finite number, got {value!r}")
        return float(value)

    def length(self, key: str) -> float | str:
        """A number [m] or the name of an uncertain parameter (default 0)."""
        value = self.table.get(key, 0.0)
        return value if isinstance(value, str) and value else self.number(key, 0.0)

    def string(self, key: str, default: str | None = None) -> str:
        value = self.table.get(key, default)
        if not isinstance(value, str) or not value:
            self.fail(key, f"must be a non-empty string, got {value!r}")
        return value

    def vector(self, key: str, size: int, default: tuple[float, ...] | None = None) -> tuple[float, ...]:
        value = self.table.get(key, default)
        if value is None:
            self.fail(key, f"missing (a list of {size} numbers)")
        if not isinstance(value, list | tuple) or len(value) != size:
            self.fail(key, f"must be a list of {size} numbers, got {value!r}")
        out = []
        for i, v in enumerate(value):
            if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
                self.fail(f"{key}[{i}]", f"must be a finite number, got {v!r}")
            out.append(float(v))
        return tuple(out)

    def sub_table(self, key: str) -> dict[str, Any]:
        value = self.table.get(key, {})
        if not isinstance(value, dict):
            self.fail(key, "must be a table")
        return value


def _checked(path: Path, key: str, build: Any, *args: Any, **kwargs: Any) -> Any:
    """``build(*args, **kwargs)``, its ValueError re-raised as RobotFileError naming ``key``."""
    try:
        return build(*args, **kwargs)
    except RobotFileError:
        raise
    except ValueError as exc:
        raise RobotFileError(f"{path}: {key}: {exc}") from exc


def dh_from_file(path: str | Path, *, phi_error: float = PHI_ERROR, phi_margin: float = PHI_MARGIN) -> RobotDescription:
    """The :class:`RobotDescription` of the robot data file ``path`` (format: module docstring).

    ``phi_error``, ``phi_margin``: defaults of a parameter's ``initial``, ``lo`` and ``hi``
    (:func:`annsym.robots.common.phi_box`).
    """
    path = Path(path)
    if not path.is_file():
        raise RobotFileError(f"{path}: no such file")
    from annsym.budget import BudgetError, read_limited

    try:
        data = tomllib.loads(read_limited(path, "toml").decode("utf-8"))
    except BudgetError as exc:
        raise RobotFileError(str(exc)) from exc
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise RobotFileError(f"{path}: not valid TOML ({exc})") from exc
    top = _Reader(path, data, "", TOP_KEYS)
    name = top.string("name")
    rows = data.get("link")
    if not isinstance(rows, list) or not rows or not all(isinstance(r, dict) for r in rows):
        top.fail("link", "needs one or more [[link]] tables")
    n_actuated = data.get("n_actuated", len(rows))
    if isinstance(n_actuated, bool) or not isinstance(n_actuated, int) or not 1 <= n_actuated <= len(rows):
        top.fail("n_actuated", f"must be an integer in 1..{len(rows)}, got {n_actuated!r}")

    dh, links, drives, names = [], [], [], []
    ranges: list[tuple[float, float]] = []
    efforts: list[float] = []
    velocities: list[float] = []
    for i, row in enumerate(rows):
        r = _Reader(path, row, f"link[{i + 1}].", LINK_KEYS)
        actuated = i < n_actuated
        joint = r.string("joint", "revolute")
        if joint not in DH_JOINT_TYPES:
            r.fail("joint", f"must be one of {', '.join(DH_JOINT_TYPES)}, got {joint!r}")
        d = r.length("d")
        if joint == "prismatic" and isinstance(d, str):
            r.fail("d", f"a prismatic joint needs a numeric offset d (q is the length), got the name {d!r}")
        dh.append(
            _checked(
                path,
                f"link[{i + 1}]",
                DHLink,
                d=d,
                a=r.length("a"),
                alpha=r.number("alpha", 0.0),
                theta_offset=r.number("theta_offset", 0.0),
                joint=joint,
            )
        )
        links.append(
            _checked(
                path,
                f"link[{i + 1}]",
                LinkInertia,
                r.number("mass"),
                r.vector("com", 3),
                r.vector("inertia", 3),
                r.vector("products", 3, (0.0, 0.0, 0.0)),
                r.string("published", "") if "published" in row else "",
            )
        )
        if not actuated:
            for key in ("drive", "range", "effort", "velocity"):
                if key in row:
                    r.fail(key, f"link {i + 1} is locked (n_actuated = {n_actuated}): no {key} allowed")
            continue
        names.append(r.string("name", f"joint{i + 1}"))
        drive = _Reader(path, r.sub_table("drive"), f"link[{i + 1}].drive.", DRIVE_KEYS)
        drives.append(
            _checked(
                path,
                f"link[{i + 1}].drive",
                JointDrive,
                motor_inertia=drive.number("motor_inertia", 0.0),
                gear_ratio=drive.number("gear_ratio", 1.0),
                viscous=drive.number("viscous", 0.0),
                coulomb_pos=drive.number("coulomb_pos", 0.0),
                coulomb_neg=drive.number("coulomb_neg", 0.0),
            )
        )
        if "range" in row:
            lo, hi = r.vector("range", 2)
            ranges.append((lo, hi))
        if "effort" in row:
            efforts.append(r.number("effort"))
        if "velocity" in row:
            velocities.append(r.number("velocity"))
    for key, given in (("range", ranges), ("effort", efforts), ("velocity", velocities)):
        if given and len(given) != n_actuated:
            top.fail("link", f"{key}: give it for every actuated link or for none ({len(given)} of {n_actuated})")

    phi_table = top.sub_table("phi")
    phi_names, phi_true, phi_lo, phi_hi, phi0 = [], [], [], [], []
    for pname, entry in phi_table.items():
        if not isinstance(entry, dict):
            top.fail(f"phi.{pname}", "must be a table with true (and optionally lo, hi, initial)")
        e = _Reader(path, entry, f"phi.{pname}.", PHI_KEYS)
        true = e.number("true")
        phi_names.append(pname)
        phi_true.append(true)
        phi_lo.append(e.number("lo", true - phi_margin * abs(true)))
        phi_hi.append(e.number("hi", true + phi_margin * abs(true)))
        phi0.append(e.number("initial", (1 - phi_error) * true))
    used = {x for row in dh for x in (row.d, row.a) if isinstance(x, str)}
    for pname in sorted(used - set(phi_names)):
        top.fail("phi", f"the links use the parameter {pname!r}: add a [phi.{pname}] table")
    for pname in phi_names:
        if pname not in used:
            top.fail(f"phi.{pname}", "no link uses this parameter (as d or a)")
    if not phi_names:
        top.fail("phi", "no uncertain parameter (p = 0); the controller needs at least one")

    rule = ""
    if "task_axes" in data:
        task_axes = _checked(path, "task_axes", parse_task_axes, data["task_axes"])
    else:
        task_axes, rule = planar_dh_task_axes(tuple(dh[:n_actuated])) or ((0, 1, 2), "")
    return _checked(
        path,
        "(robot)",
        RobotDescription,
        name=name,
        dh=tuple(dh),
        links=tuple(links),
        drives=tuple(drives),
        n_actuated=n_actuated,
        phi_names=tuple(phi_names),
        phi_true=tuple(phi_true),
        phi_lo=tuple(phi_lo),
        phi_hi=tuple(phi_hi),
        phi0=tuple(phi0),
        task_axes=task_axes,
        gravity=top.vector("gravity", 3, GRAVITY),
        joint_ranges=tuple(ranges),
        reference=top.string("reference", "robot data file " + path.name),
        joint_names=tuple(names),
        effort_limits=tuple(efforts),
        velocity_limits=tuple(velocities),
        task_axes_rule=rule,
    )
