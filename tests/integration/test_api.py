"""The Python API: ``import annsym`` gives what a user needs (Scenario, load_robot,
ControllerParams, simulate, SimulationConfig, summary, generate) while loading neither sim/,
codegen/ nor matplotlib until a simulation or a generation is asked for."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]


def test_import_annsym_stays_light():
    """``import annsym`` imports no module of sim/, codegen/, matplotlib or yourdfpy."""
    code = (
        "import sys, annsym\n"
        "heavy = [m for m in sys.modules if m.split('.')[0] in ('sim', 'codegen', 'matplotlib', 'yourdfpy')]\n"
        "print(','.join(heavy))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, check=True)
    assert out.stdout.strip() == ""


def test_exports_and_docstrings():
    """Every exported name resolves, and the runners carry docstrings with units."""
    import annsym

    for name in annsym.__all__:
        assert getattr(annsym, name) is not None, name
    from annsym import ControllerParams, Scenario, SimulationConfig, generate, load_robot, simulate, summary

    assert "[s]" in simulate.__doc__ and "[Hz]" in SimulationConfig.__doc__
    assert generate.__doc__ and summary.__doc__ and load_robot.__doc__
    assert Scenario().params == ControllerParams()
    with pytest.raises(AttributeError, match="no attribute 'nope'"):
        annsym.nope  # noqa: B018


def test_simulate_through_the_api():
    """annsym.simulate runs a short sampled run of the paper's scenario; its rows start at
    t = 0 and end at the duration, one per log period."""
    import annsym

    result = annsym.simulate(None, annsym.SimulationConfig(mode="sampled", duration=0.2), quiet=True)
    t = result.column("t")
    assert len(t) == 201 and t[0] == 0.0 and abs(t[-1] - 0.2) < 1e-12
    facts = annsym.summary(result)
    assert np.isfinite(facts["max_abs_tau"]) and facts["backend"] == "python"


def test_generate_through_the_api(tmp_path):
    """annsym.generate writes the paper's tree (the committed generated_c/ byte for byte is
    proven by the codegen tests; here: the manifest and its files)."""
    import annsym

    manifest = annsym.generate(tmp_path / "tree")
    assert (tmp_path / "tree" / "manifest.json").is_file()
    assert manifest["content_hash"]
    assert all((tmp_path / "tree" / rel).is_file() for rel in manifest["files"])
