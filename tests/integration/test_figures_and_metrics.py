"""What a run reports, honestly: the tracking metrics name their window (per-axis maximum and
norm of e1, and when a run is too short for the window), and the figures name the robot and
its joints, show the steady state after the transient on its own scale, draw the torque limits
wherever they are set, and show how much of a periodic trajectory a short run covers."""

from __future__ import annotations

import numpy as np
import pytest

from annsym.robots import load_robot
from annsym.scenario import Scenario
from sim import plots
from sim.main_job import render_report
from sim.outputs import MIN_WINDOW_S, SETTLE_TIME_S, metrics_window, summary, tracking_line
from sim.simulate import SimulationConfig, simulate
from tests.arms import DATA

pytestmark = pytest.mark.needs_tool("gcc")

#: the SCARA's actuated joints, as its URDF names them
SCARA_JOINTS = ["shoulder", "elbow", "quill", "wrist"]
#: torque limits far above what the run needs: set, never reached (the derived gains ask for
#: 681 N m of the shoulder at the first sample, 5.8 % of the reach off the reference)
LIMITS = (2000.0, 400.0, 300.0, 200.0)


@pytest.fixture(scope="module")
def scara_run():
    """1.5 s of the SCARA (its derived circle, period 10 s) with torque limits set."""
    robot = load_robot(DATA / "scara.urdf", tip="tool0").description
    scenario = Scenario(robot=robot).with_params(tau_max=LIMITS)
    return simulate(scenario, SimulationConfig(mode="sampled", duration=1.5), quiet=True, warn=False)


@pytest.fixture(scope="module")
def drawn(scara_run, tmp_path_factory):
    """The figures of the run, kept as matplotlib figures (by name) as well as written."""
    figures = {}
    save = plots._save

    def keep(fig, path):
        figures[path.name] = fig
        return save(fig, path)

    plots._save = keep
    try:
        plots.draw(plots.figure_data(scara_run), tmp_path_factory.mktemp("figures"))
    finally:
        plots._save = save
    return figures


def test_metrics_window_says_when_a_run_is_too_short():
    """The window t ≥ 1 s of a 1 s run is one instant (too short, with a note); of a 2 s run it
    covers MIN_WINDOW_S and is not."""
    short = metrics_window(np.linspace(0.0, 1.0, 1001))
    assert short["too_short"] and short["rows"] == 1 and "covers 0 s (1 row)" in short["note"]
    full = metrics_window(np.linspace(0.0, SETTLE_TIME_S + MIN_WINDOW_S, 2001))
    assert not full["too_short"] and "note" not in full and full["name"] == "t >= 1 s"


def test_summary_reports_axis_maximum_and_norm(scara_run):
    """summary.json: the largest |e1_i| and the largest ‖e1‖ over the window, and both at the
    end, each computed from the log; the window named and flagged too short for 1.5 s."""
    s = summary(scara_run)
    t, e1 = scara_run.column("t"), scara_run.block("e1")
    late = t >= SETTLE_TIME_S - 1e-12
    assert s["max_abs_e1_after_1s"] == pytest.approx(np.abs(e1[late]).max(), rel=1e-12)
    assert s["max_norm_e1_after_1s"] == pytest.approx(np.linalg.norm(e1[late], axis=1).max(), rel=1e-12)
    assert s["final_max_abs_e1"] == pytest.approx(np.abs(e1[-1]).max(), rel=1e-12)
    assert s["final_e1_norm"] == pytest.approx(np.linalg.norm(e1[-1]), rel=1e-12)
    assert s["metrics_window"]["too_short"] and "too short for the window" in tracking_line(s)


def test_report_marks_a_run_too_short_for_the_window(scara_run):
    """report.md names the window in its headings and marks a run too short for it."""
    s = summary(scara_run)
    text = render_report(
        {"scenario": "x", "derived_defaults": [], "steps": {"qemu_float": s}, "checks": {}} | {"wall_time_s": 1.0}
    )
    assert "max norm e1, t >= 1 s [mm]" in text and "max abs e1 per axis, t >= 1 s [mm]" in text
    assert "| qemu_float * |" in text and "too short for the window: qemu_float: the run ends at t = 1.5 s" in text


def test_figures_name_the_robot_and_the_joints(drawn, scara_run):
    """Each figure's title names the robot; Fig. 4 names the URDF's joints, not numbers."""
    name = scara_run.scenario.robot.name
    assert name in drawn[plots.FIGURES["fig2"]].axes[0].get_title()
    for key in ("fig3", "fig4"):
        assert name in drawn[plots.FIGURES[key]]._suptitle.get_text()
    labels = [ax.get_ylabel().split("\n") for ax in drawn[plots.FIGURES["fig4"]].axes[::2]]
    assert [name for name, _ in labels] == SCARA_JOINTS
    units = [unit for _, unit in labels]
    assert units == ["$\\tau$ [N m]", "$\\tau$ [N m]", "$\\tau$ [N]", "$\\tau$ [N m]"]  # the quill is prismatic


def test_steady_state_panels_and_limit_lines(drawn, scara_run):
    """Figs. 3 and 4 have a second column over t ≥ 1 s whose y-range is that of the signal
    there (not the start's peaks); Fig. 4 draws ±τ_max on each joint's whole-run panel although
    the limits never acted."""
    fig3, fig4 = drawn[plots.FIGURES["fig3"]], drawn[plots.FIGURES["fig4"]]
    m, n = scara_run.block("e1").shape[1], len(SCARA_JOINTS)
    assert len(fig3.axes) == 2 * m and len(fig4.axes) == 2 * n
    t, tau = scara_run.column("t"), scara_run.block("tau")
    late = t >= SETTLE_TIME_S
    for i in range(n):
        whole, after = fig4.axes[2 * i], fig4.axes[2 * i + 1]
        lo, hi = after.get_ylim()
        assert lo <= tau[late, i].min() and hi >= tau[late, i].max()
        assert hi - lo < 1.2 * np.ptp(tau[late, i]) + 1e-9
        levels = sorted({float(line.get_ydata()[0]) for line in whole.lines[1:]})
        assert levels == [-LIMITS[i], LIMITS[i]]
    assert not scara_run.block("sat").any()


def test_short_run_shows_what_it_covers(drawn, scara_run):
    """Fig. 2 of a 1.5 s run of a 10 s circle draws the whole circle and says 15 % was run."""
    data = plots.figure_data(scara_run)
    assert data["cycle_s"] == 10.0 and data["xd_cycle"].shape == (400, 3)
    title = drawn[plots.FIGURES["fig2"]].axes[0].get_title()
    assert "covers 1.5 s of the trajectory's 10 s cycle (15 %)" in title
