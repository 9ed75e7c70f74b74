"""The uncertainty set of a study: a TOML file, parsed and validated.

Format (every table optional but ``[keys]``)::

    samples = 200          # Monte-Carlo samples (annsym study --samples overrides)
    seed = 0               # seed of the draws (--seed overrides)
    duration = 10.0        # simulated time per sample [s] (--duration overrides)
    settle_time = 1.0      # figures "after the transient" use t >= settle_time [s]

    [keys.payload]         # one table per uncertain key (study.keys.key_names())
    dist = "uniform"       # uniform (low, high) | normal (mean, std) | choice (values)
    low = 0.0              # | integers (low, high, both included) | fixed (value)
    high = 2.0
    grid = [0.0, 1.0, 2.0] # the values of a grid sweep (annsym study --grid)

A vector key (``phi_error``: p entries, ``q0_offset``: n) draws each entry from its
distribution (``low``/``high``/``mean``/``std``/``value`` may be a number or one per entry);
a grid value is broadcast to every entry. Errors name the file and the key:
``FILE: keys.payload.high: must be > low``.
"""

from __future__ import annotations

import difflib
import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from annsym.budget import BudgetError, read_limited
from annsym.scenario import Scenario
from study.keys import key_is_integer, key_names, key_size

#: the uncertainty set for the paper's scenario (and a starting point for any robot)
DEFAULT_SET = Path(__file__).with_name("default_set.toml")

#: accepted fields of each distribution (the first ones required)
DISTRIBUTIONS: dict[str, tuple[tuple[str, ...], tuple[str, ...]]] = {
    "uniform": (("low", "high"), ()),
    "normal": (("std",), ("mean",)),
    "choice": (("values",), ()),
    "integers": (("low", "high"), ()),
    "fixed": (("value",), ()),
}
TOP_LEVEL = ("samples", "seed", "duration", "settle_time", "keys")


class UncertaintySetError(ValueError):
    """An invalid uncertainty set: one line naming the file and the key."""


@dataclass(frozen=True)
class KeySpec:
    """One key of the set: ``dist`` and its fields (``params``), and an optional ``grid``."""

    name: str
    dist: str | None
    params: dict[str, Any]
    grid: tuple[float, ...] | None
    size: int

    def draw(self, rng: np.random.Generator) -> np.ndarray:
        """One value (``size`` entries) drawn with ``rng``."""
        p, size = self.params, self.size
        if self.dist == "uniform":
            return rng.uniform(np.broadcast_to(p["low"], size), np.broadcast_to(p["high"], size))
        if self.dist == "normal":
            return rng.normal(np.broadcast_to(p.get("mean", 0.0), size), np.broadcast_to(p["std"], size))
        if self.dist == "choice":
            values = np.asarray(p["values"], dtype=float)
            return values[rng.integers(0, len(values), size)]
        if self.dist == "integers":
            lo, hi = np.broadcast_to(p["low"], size), np.broadcast_to(p["high"], size)
            return rng.integers(lo, hi, endpoint=True).astype(float)
        return np.broadcast_to(np.asarray(p["value"], dtype=float), size).copy()


@dataclass(frozen=True)
class UncertaintySet:
    """A parsed set: its keys (sorted by name), the study settings, and the file it came from."""

    keys: tuple[KeySpec, ...]
    samples: int = 100
    seed: int = 0
    duration: float = 10.0
    settle_time: float = 1.0
    source: str = ""
    raw: dict[str, Any] = field(default_factory=dict, compare=False, repr=False)

    def key(self, name: str) -> KeySpec:
        return next(k for k in self.keys if k.name == name)


def _fail(source: str, where: str, rule: str) -> UncertaintySetError:
    return UncertaintySetError(f"{source}: {where}: {rule}")


def _number(source: str, where: str, value: Any, *, integer: bool = False) -> float:
    ok = isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value)
    if not ok or (integer and not float(value).is_integer()):
        raise _fail(source, where, f"must be a finite {'integer' if integer else 'number'}, got {value!r}")
    return float(value)


def _numbers(source: str, where: str, value: Any, size: int, *, integer: bool = False) -> float | tuple[float, ...]:
    """A number, or a list of ``size`` numbers."""
    if isinstance(value, list):
        if len(value) != size:
            raise _fail(source, where, f"needs one number or {size} numbers, got {len(value)}")
        return tuple(_number(source, f"{where}[{k}]", v, integer=integer) for k, v in enumerate(value))
    return _number(source, where, value, integer=integer)


def _key_spec(source: str, name: str, table: Any, scenario: Scenario) -> KeySpec:
    where = f"keys.{name}"
    if name not in key_names():
        hint = difflib.get_close_matches(name, key_names(), n=1)
        raise _fail(source, where, "unknown key" + (f"; did you mean {hint[0]!r}?" if hint else ""))
    if not isinstance(table, dict):
        raise _fail(source, where, "must be a table ([keys.NAME] with dist = ... and its fields)")
    size = key_size(name, scenario)
    integer = key_is_integer(name)
    dist = table.get("dist")
    grid = table.get("grid")
    if dist is None and grid is None:
        raise _fail(source, where, "needs dist = ... (Monte-Carlo) or grid = [...] (sweep)")
    allowed = {"dist", "grid"}
    params: dict[str, Any] = {}
    if dist is not None:
        if dist not in DISTRIBUTIONS:
            raise _fail(source, f"{where}.dist", f"must be one of {', '.join(DISTRIBUTIONS)}, got {dist!r}")
        required, optional = DISTRIBUTIONS[dist]
        allowed |= {*required, *optional}
        for f in required:
            if f not in table:
                raise _fail(source, where, f"dist = {dist!r} needs {', '.join(required)}")
        for f in (*required, *optional):
            if f not in table:
                continue
            if f == "values":
                values = table[f]
                if not isinstance(values, list) or not values:
                    raise _fail(source, f"{where}.values", "must be a non-empty list of numbers")
                params[f] = tuple(
                    _number(source, f"{where}.values[{k}]", v, integer=integer) for k, v in enumerate(values)
                )
            else:
                params[f] = _numbers(
                    source, f"{where}.{f}", table[f], size, integer=integer or (dist == "integers" and f != "std")
                )
        if dist in ("uniform", "integers") and np.any(np.asarray(params["low"]) > np.asarray(params["high"])):
            raise _fail(source, f"{where}.high", "must be >= low")
        if dist == "normal" and np.any(np.asarray(params["std"]) < 0):
            raise _fail(source, f"{where}.std", "must be >= 0")
    for f in table:
        if f not in allowed:
            fields = sorted(allowed - {"dist"})
            raise _fail(source, f"{where}.{f}", f"unknown field (this key takes dist, {', '.join(fields)})")
    grid_values = None
    if grid is not None:
        if not isinstance(grid, list) or not grid:
            raise _fail(source, f"{where}.grid", "must be a non-empty list of numbers")
        grid_values = tuple(_number(source, f"{where}.grid[{k}]", v, integer=integer) for k, v in enumerate(grid))
    return KeySpec(name, dist, params, grid_values, size)


def parse(data: dict[str, Any], scenario: Scenario, source: str = "<set>") -> UncertaintySet:
    """An :class:`UncertaintySet` from a parsed TOML mapping, for ``scenario``'s robot (the
    sizes of its vector keys)."""
    for k in data:
        if k not in TOP_LEVEL:
            hint = difflib.get_close_matches(k, TOP_LEVEL, n=1)
            raise _fail(source, k, "unknown setting" + (f"; did you mean {hint[0]!r}?" if hint else ""))
    keys = data.get("keys", {})
    if not isinstance(keys, dict) or not keys:
        raise _fail(source, "keys", "needs at least one [keys.NAME] table")
    specs = tuple(_key_spec(source, name, keys[name], scenario) for name in sorted(keys))
    settings: dict[str, Any] = {}
    for name, integer, rule in (
        ("samples", True, lambda v: v >= 1),
        ("seed", True, lambda v: v >= 0),
        ("duration", False, lambda v: v > 0),
        ("settle_time", False, lambda v: v >= 0),
    ):
        if name in data:
            v = _number(source, name, data[name], integer=integer)
            if not rule(v):
                raise _fail(source, name, f"out of range: {data[name]!r}")
            settings[name] = int(v) if integer else v
    return UncertaintySet(specs, source=source, raw=data, **settings)


def load(path: str | Path, scenario: Scenario) -> UncertaintySet:
    """The uncertainty set in the TOML file ``path`` for ``scenario``."""
    path = Path(path)
    try:
        text = read_limited(path, "toml").decode("utf-8")
    except BudgetError as exc:
        raise UncertaintySetError(str(exc)) from exc
    except OSError as exc:
        raise UncertaintySetError(f"{path}: cannot read: {exc.strerror or exc}") from exc
    except UnicodeDecodeError as exc:
        raise UncertaintySetError(f"{path}: not UTF-8 text") from exc
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise UncertaintySetError(f"{path}: not valid TOML: {exc}") from exc
    return parse(data, scenario, str(path))


__all__ = ["DEFAULT_SET", "KeySpec", "UncertaintySet", "UncertaintySetError", "load", "parse"]
