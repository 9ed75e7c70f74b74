"""Strict JSON text for every file the tool writes (summary.json, manifest.json, claims.json, …).

Python's :mod:`json` writes ``Infinity`` and ``NaN`` for non-finite floats, which JSON does not
have and strict readers (``jq``, JavaScript's ``JSON.parse``) refuse. Here a non-finite number
becomes ``null``: "no limit" for an actuator limit of ``inf``, "not defined" for a figure that
could not be computed. NumPy scalars and arrays and tuples become plain numbers and lists.
:func:`read_limits` turns the ``null`` of a limit back into ``inf``.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["dumps", "jsonable", "read_limits", "write"]


def jsonable(value: Any) -> Any:
    """``value`` with every non-finite float replaced by None, NumPy values made plain
    (scalars to numbers, arrays to lists) and tuples made lists; mappings keep their keys."""
    if isinstance(value, bool) or value is None or isinstance(value, str | int):
        return value
    if isinstance(value, float | np.floating):
        return float(value) if math.isfinite(value) else None
    if isinstance(value, np.integer | np.bool_):
        return value.item()
    if isinstance(value, np.ndarray):
        return jsonable(value.tolist())
    if isinstance(value, Mapping):
        return {key: jsonable(item) for key, item in value.items()}
    if isinstance(value, Sequence | set | frozenset):
        return [jsonable(item) for item in value]
    return value  # anything else: json.dumps says what it cannot write


def dumps(data: Any, *, indent: int | None = 2, sort_keys: bool = True, ensure_ascii: bool = True) -> str:
    """``data`` as strict JSON text (:func:`jsonable`; ``allow_nan=False`` as a guard) ending
    in a newline."""
    return (
        json.dumps(jsonable(data), indent=indent, sort_keys=sort_keys, ensure_ascii=ensure_ascii, allow_nan=False)
        + "\n"
    )


def write(path: Path | str, data: Any, **options: Any) -> None:
    """Write ``data`` to ``path`` as :func:`dumps` text (``options``: those of :func:`dumps`)."""
    Path(path).write_text(dumps(data, **options))


def read_limits(values: Sequence[float | None] | None) -> list[float]:
    """A limit vector read back from JSON: ``null`` entries (no limit) as ``inf``."""
    return [math.inf if v is None else float(v) for v in (values or [])]
