"""Every JSON file the tool writes is strict JSON: ``null`` for "no limit" or "not defined",
never the ``Infinity``/``NaN`` that Python's json writes and strict readers (jq, JavaScript)
refuse. Each file is parsed with ``parse_constant`` raising."""

from __future__ import annotations

import ast
import json
import math
from pathlib import Path

import numpy as np
import pytest

from annsym import strict_json
from annsym.cli import main

pytestmark = pytest.mark.needs_tool("gcc")

ROOT = Path(__file__).resolve().parents[2]
#: the packages whose modules write files
PACKAGES = ("annsym", "codegen", "sim", "study")


def _refuse(name: str) -> None:
    raise ValueError(f"not strict JSON: {name}")


def strict_load(path: Path) -> object:
    """``path`` parsed as strict JSON (Infinity, -Infinity and NaN refused)."""
    return json.loads(path.read_text(), parse_constant=_refuse)


def check_tree(folder: Path) -> list[Path]:
    """Every ``*.json`` below ``folder``, each parsed strictly; returns them."""
    files = sorted(folder.rglob("*.json"))
    for path in files:
        strict_load(path)
    return files


def test_dumps_writes_null_for_non_finite_numbers():
    """Non-finite floats (Python's and NumPy's, in lists, tuples and arrays) become null."""
    data = {"a": math.inf, "b": (1.0, -math.inf), "c": np.array([np.nan, 2.0]), "d": np.float32(np.inf), "e": 3}
    text = strict_json.dumps(data)
    assert json.loads(text, parse_constant=_refuse) == {
        "a": None,
        "b": [1.0, None],
        "c": [None, 2.0],
        "d": None,
        "e": 3,
    }
    assert strict_json.read_limits([None, 5.0]) == [math.inf, 5.0]


def test_simulate_summary_is_strict(tmp_path):
    """``annsym simulate`` with a torque limit on one joint and none on the others (and no rate
    limit): summary.json holds null where there is no limit, in the limits and the parameters."""
    cfg = tmp_path / "limits.toml"
    cfg.write_text("tau_max = [200.0, inf, inf]\n")
    out = tmp_path / "sim"
    argv = ["simulate", "--mode", "sampled", "--duration", "0.3", "--config", str(cfg), "--out", str(out)]
    assert main([*argv, "--no-figures", "--quiet"]) == 0
    (path,) = check_tree(out)
    data = strict_load(path)
    assert data["tau_max"] == [200.0, None, None] and data["dtau_max"] == [None] * 3
    assert data["parameters"]["tau_max"] == [200.0, None, None] and data["parameters"]["dtau_max"] is None


def test_generated_manifests_are_strict(tmp_path):
    """The committed manifest and one ``annsym generate --out`` writes (the paper's limits are
    infinite: null)."""
    strict_load(ROOT / "generated_c" / "manifest.json")
    assert main(["generate", "--out", str(tmp_path / "gen")]) == 0
    (path,) = check_tree(tmp_path / "gen")
    assert strict_load(path)["defaults"]["params"]["tau_max"] == [None] * 3


def test_build_and_study_outputs_are_strict(tmp_path):
    """``annsym build --target host`` (size.json, the controller's manifest) and ``annsym study``
    with 2 samples (summary.json)."""
    assert main(["build", "--target", "host", "--out", str(tmp_path / "build")]) == 0
    assert {p.name for p in check_tree(tmp_path / "build")} == {"size.json", "manifest.json"}
    argv = ["study", "--samples", "2", "--duration", "0.3", "--out", str(tmp_path / "study")]
    assert main([*argv, "--no-figures", "--quiet"]) == 0
    assert [p.name for p in check_tree(tmp_path / "study")] == ["summary.json"]


def json_writers(tree: ast.AST) -> list[int]:
    """Lines of ``tree`` that write JSON other than through annsym.strict_json: a call of
    ``json.dump``, or ``json.dumps`` inside a ``write_text``/``write`` call."""
    lines = []
    for node in ast.walk(tree):
        if not isinstance(node, ast.Call) or not isinstance(node.func, ast.Attribute):
            continue
        f = node.func
        if isinstance(f.value, ast.Name) and f.value.id == "json" and f.attr == "dump":
            lines.append(node.lineno)
        if f.attr in ("write_text", "write"):
            for arg in ast.walk(node):
                if isinstance(arg, ast.Attribute) and arg.attr == "dumps" and getattr(arg.value, "id", "") == "json":
                    lines.append(node.lineno)
    return lines


def test_every_json_file_goes_through_the_strict_writer():
    """No module writes a JSON file but through :mod:`annsym.strict_json` (json.dumps stays
    allowed for hashing keys)."""
    offenders = []
    for package in PACKAGES:
        for path in sorted((ROOT / package).rglob("*.py")):
            if path.name == "strict_json.py":
                continue
            tree = ast.parse(path.read_text(), str(path))
            offenders += [f"{path.relative_to(ROOT)}:{line}" for line in json_writers(tree)]
    assert offenders == []
