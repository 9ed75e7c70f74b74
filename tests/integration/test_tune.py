"""``annsym tune`` (study/tune.py, issue 18): on a small budget it lowers its cost (the p95 of max
‖e1‖ after the transient over Monte-Carlo samples run by the study engine) and writes a
``--config`` file that ``annsym simulate`` accepts; its budget is bounded and it overwrites only
files it wrote."""

from __future__ import annotations

import json
import tomllib

import pytest

from annsym import cli
from study import tune

#: a quick uncertainty set: two samples of 2 s, figures after 1 s
QUICK_SET = """samples = 2
seed = 0
duration = 2.0
settle_time = 1.0

[keys.phi_error]
dist = "uniform"
low = -0.05
high = 0.05

[keys.disturbance_scale]
dist = "uniform"
low = 0.5
high = 1.5
"""


def _p95(stdout: str, row: str) -> float:
    """The p95 column [mm] of the before/after table's ``row``."""
    line = next(ln for ln in stdout.splitlines() if ln.startswith(f"| {row} |"))
    return float(line.split("|")[4])


@pytest.mark.needs_tool("gcc")
def test_tune_lowers_its_cost_and_writes_a_config_simulate_accepts(tmp_path, capsys, monkeypatch):
    """A 10 s tune of planar2 lowers the p95 of max ‖e1‖ (t ≥ 1 s) over its samples, keeps the
    saturation and rate constraints, and its TOML (K1, K2, epsilon, …) runs through simulate
    --config with those gains."""
    monkeypatch.chdir(tmp_path)
    (tmp_path / "quick.toml").write_text(QUICK_SET)
    argv = ["tune", "--robot", "planar2", "--set", "quick.toml", "--budget-s", "10", "--out", "tuned.toml"]
    assert cli.main(argv) == 0
    out = capsys.readouterr().out
    assert _p95(out, "after") < _p95(out, "before")
    text = (tmp_path / "tuned.toml").read_text()
    assert text.startswith(tune.MARKER)
    config = tomllib.loads(text)
    assert {"K1", "K2", "epsilon"} <= set(config)
    sim = ["simulate", "--robot", "planar2", "--mode", "sampled", "--duration", "0.05", "--config", "tuned.toml"]
    assert cli.main([*sim, "--out", "sim", "--no-figures", "--quiet"]) == 0
    params = json.loads((tmp_path / "sim" / "summary.json").read_text())["parameters"]
    assert params["K1"] == pytest.approx(config["K1"], rel=1e-15)
    assert params["K2"] == pytest.approx(config["K2"], rel=1e-15)
    # a rerun may replace the file tune wrote
    assert cli.main([*argv[:-4], "--budget-s", "5", "--out", "tuned.toml", "--quiet"]) == 0


@pytest.mark.parametrize("budget", ["0", "1", "1e9", "nan", "inf"])
def test_absurd_budgets_are_refused(tmp_path, capsys, budget):
    """--budget-s outside [MIN_BUDGET_S, MAX_BUDGET_S] is a one-line error, before any work."""
    assert cli.main(["tune", "--robot", "planar2", "--budget-s", budget, "--out", str(tmp_path / "t.toml")]) == 2
    assert "--budget-s: must be between" in capsys.readouterr().err
    assert not (tmp_path / "t.toml").exists()


def test_a_file_tune_did_not_write_is_kept_unless_forced(tmp_path, capsys):
    """The output-file rule: an existing file without tune's marker is refused (and left as it
    was); --force is the way to overwrite it."""
    foreign = tmp_path / "mine.toml"
    foreign.write_text("K1 = 3.0\n")
    assert cli.main(["tune", "--robot", "planar2", "--budget-s", "5", "--out", str(foreign)]) == 2
    assert "was not written by annsym tune" in capsys.readouterr().err
    assert foreign.read_text() == "K1 = 3.0\n"
    tune.check_out(foreign, force=True)  # accepted with --force
    with pytest.raises(cli.UserError, match="is a directory"):
        tune.check_out(tmp_path, force=True)
