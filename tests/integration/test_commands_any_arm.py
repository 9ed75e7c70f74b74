"""Every command on any arm: the trees a command builds for itself hold the scenario's
parameters (derived defaults included, DESIGN "defaults must travel"), and ``--task-axes`` (or
the plane a planar chain moves in) reaches every command with the scenario options."""

from __future__ import annotations

import argparse
import importlib
import json

import numpy as np
import pytest

from annsym.cli import SUBCOMMANDS, main, scenario_from_args
from annsym.robots import load_robot
from annsym.scenario import Scenario
from annsym.strict_json import read_limits
from tests.arms import ARMS, DATA, urdf_path

pytestmark = pytest.mark.needs_tool("gcc")

#: the example-robot-data double pendulum (two parallel x axes) and its tip
DOUBLE_PENDULUM = ("double_pendulum_description/urdf/double_pendulum.urdf", "link2")


def double_pendulum() -> str:
    """The double pendulum's URDF (skipped where example-robot-data is not installed)."""
    return str(urdf_path("ur5").parents[2] / DOUBLE_PENDULUM[0])


def bench_args(*argv: str) -> argparse.Namespace:
    """The options of ``annsym bench argv``, parsed by the command's own parser."""
    from codegen import bench

    parser = argparse.ArgumentParser()
    bench.add_arguments(parser)
    return parser.parse_args(list(argv))


def tree_parameters(tree) -> dict[str, list[float]]:
    """The default parameters a generated tree holds (its manifest), limits as inf."""
    defaults = json.loads((tree / "manifest.json").read_text())["defaults"]
    return {k: read_limits(v) for k, v in defaults["params"].items()} | {"sample_rate": [defaults["sample_rate"]]}


def scenario_parameters(scenario: Scenario) -> dict[str, list[float]]:
    """The runtime parameters of ``scenario`` in the manifest's form."""
    vec = scenario.runtime_vectors()
    return {k: [float(x) for x in np.ravel(v)] for k, v in vec.items()} | {"sample_rate": [scenario.sample_rate]}


@pytest.mark.parametrize("robot", ["ur5", "planar2"])
def test_bench_tree_holds_the_scenario_parameters(robot):
    """The tree ``annsym bench`` measures (and the firmware it compiles) holds the parameters of
    the scenario the options describe, derived defaults included (a URDF arm's K2, δ_M1, ε1 and
    rate), not the paper's gains sized for the arm."""
    from codegen.bench import scenario_and_tree
    from codegen.qemu import build_scenario

    argv = ["--robot", "planar2"] if robot == "planar2" else ["--robot", str(urdf_path(robot)), "--tip", "tool0"]
    scenario, tree = scenario_and_tree(bench_args(*argv))
    if robot == "ur5":
        assert {"K2", "epsilon", "sample_rate"} <= set(scenario.derived)
    assert tree_parameters(tree) == scenario_parameters(scenario)
    assert build_scenario(scenario).params == scenario.params
    # the example's default log period is a whole number of samples at the tree's rate
    samples = json.loads((tree / "manifest.json").read_text())["scenario"]["log_period"] * scenario.sample_rate
    assert samples == pytest.approx(round(samples), rel=1e-12) and samples >= 1


def test_bench_runs_on_a_urdf_arm(tmp_path, capsys):
    """``annsym bench`` on UR5 (host rows, short runs) replays its own closed loop with the
    derived defaults to the end and prints its table."""
    out = tmp_path / "bench.json"
    argv = ["bench", "--robot", str(urdf_path("ur5")), "--tip", "tool0", "--builds", "speed_double"]
    assert main([*argv, "--steps", "500", "--runs", "1", "--no-m4", "--no-callgrind", "--json", str(out)]) == 0
    assert capsys.readouterr().out.startswith("robot ur5 (n = 6, m = 3")
    (row,) = json.loads(out.read_text(), parse_constant=_refuse)
    assert row["robot"] == "ur5" and row["ns_per_step"] > 0


def _refuse(name: str) -> None:
    raise ValueError(f"not strict JSON: {name}")


def scenario_commands() -> list[str]:
    """The subcommands whose parser has the scenario options (``--robot``)."""
    out = []
    for name, (module, _) in SUBCOMMANDS.items():
        parser = argparse.ArgumentParser()
        importlib.import_module(module).add_arguments(parser)
        if any("--robot" in a.option_strings for a in parser._actions):
            out.append(name)
    return out


def test_every_scenario_command_takes_task_axes():
    """Every command with ``--robot`` (verify's own parser included) takes ``--task-axes``."""
    commands = scenario_commands()
    assert {"verify", "simulate", "generate", "build", "bench", "run", "study"} <= set(commands)
    for name in commands:
        parser = argparse.ArgumentParser()
        importlib.import_module(SUBCOMMANDS[name][0]).add_arguments(parser)
        assert any("--task-axes" in a.option_strings for a in parser._actions), name


def test_task_axes_option_reaches_the_scenario():
    """``--task-axes xz`` on UR5 gives m = 2 on the x and z axes of the base."""
    from sim import cli as sim_cli

    parser = argparse.ArgumentParser()
    sim_cli.add_arguments(parser)
    args = parser.parse_args(["--robot", str(urdf_path("ur5")), "--tip", "tool0", "--task-axes", "xz"])
    scenario = scenario_from_args(args)
    assert scenario.robot.task_axes == (0, 2) and scenario.robot.m == 2
    assert "task_axes" not in scenario.derived


def test_planar_chain_gets_its_plane():
    """A chain whose joint axes are all parallel (the double pendulum: both along x) moves its
    tip in the plane normal to them: the task axes are y, z, listed as derived with their rule.
    A SCARA (parallel z axes and a prismatic z joint) is not planar and keeps x, y, z."""
    pendulum = load_robot(double_pendulum(), tip=DOUBLE_PENDULUM[1]).description
    assert pendulum.task_axes == (1, 2) and "parallel to x" in pendulum.task_axes_rule
    # link2 lies on joint 2's axis (its scenario is refused: J has rank 1); the simple variant's
    # tip link3 moves with both joints and gets the same plane, listed among the derived defaults
    simple = load_robot(urdf_path("double_pendulum"), tip=ARMS["double_pendulum"].tip).description
    assert simple.task_axes == (1, 2)
    assert Scenario(robot=simple).derived[0] == "task_axes"
    scara = load_robot(DATA / "scara.urdf", tip="tool0").description
    assert scara.task_axes == (0, 1, 2) and scara.task_axes_rule == ""
    explicit = load_robot(double_pendulum(), tip=DOUBLE_PENDULUM[1], task_axes="yz").description
    assert explicit.task_axes_rule == ""


#: a planar two-link arm as a DH robot data file without task_axes (every twist 0)
PLANAR_DH = """name = "planar_rr"
[[link]]
a = "l1"
mass = 1.0
com = [-0.2, 0.0, 0.0]
inertia = [0.01, 0.01, 0.01]
[[link]]
a = "l2"
mass = 1.0
com = [-0.2, 0.0, 0.0]
inertia = [0.01, 0.01, 0.01]
[phi.l1]
true = 0.4
[phi.l2]
true = 0.3
"""


def test_planar_robot_file_gets_its_plane(tmp_path):
    """A DH data file of revolute joints with every twist 0 or π and no task_axes key moves in
    the base's xy plane: task axes x, y with their rule; task_axes in the file, or the option,
    overrides it; the SCARA's prismatic row keeps x, y, z."""
    path = tmp_path / "planar_rr.toml"
    path.write_text(PLANAR_DH)
    desc = load_robot(path).description
    assert desc.task_axes == (0, 1) and "parallel to z" in desc.task_axes_rule
    assert load_robot(path, task_axes="x").description.task_axes_rule == ""
    path.write_text('task_axes = "x"\n' + PLANAR_DH)
    assert load_robot(path).description.task_axes == (0,)
    assert load_robot(DATA / "scara_dh.toml").description.task_axes == (0, 1, 2)


def test_verify_runs_on_the_double_pendulum(capsys):
    """The issue's command: ``annsym verify`` on the 2-joint double pendulum passes every check
    and names the task axes it chose."""
    assert main(["verify", "--robot", double_pendulum(), "--tip", DOUBLE_PENDULUM[1], "--samples", "50"]) == 0
    assert "task axes: yz (every joint axis is parallel to x" in capsys.readouterr().out


def test_too_many_task_axes_say_how_to_choose(capsys):
    """A 2-joint chain asked for three task axes is refused in one line naming --task-axes."""
    argv = ["verify", "--robot", double_pendulum(), "--tip", DOUBLE_PENDULUM[1], "--task-axes", "xyz"]
    assert main(argv) == 2
    assert "--task-axes" in capsys.readouterr().err


def test_bench_says_when_its_recorded_loop_fails(tmp_path):
    """A bench driver whose recorded closed loop stops (exit status 3, the reason on stderr) is
    one user error naming the reason, not a CalledProcessError traceback."""
    from annsym.cli import UserError
    from codegen.bench import time_per_step

    exe = tmp_path / "bench"
    exe.write_text("#!/bin/sh\necho 'the recorded closed loop stopped: annsym_step returned an error' >&2\nexit 3\n")
    exe.chmod(0o755)
    with pytest.raises(UserError, match=r"bench: the recorded closed loop stopped.*annsym simulate --mode sampled"):
        time_per_step(exe, 10, 1)
