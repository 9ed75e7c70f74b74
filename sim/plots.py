"""The paper's three figures from one run: Fig. 2 (the path: 3-D for m = 3 task axes, planar for
m = 2, against time for m = 1), Fig. 3 (e1, one panel per task axis), Fig. 4 (τ, one per joint)."""

from __future__ import annotations

from pathlib import Path

from annsym.trajectory import Line
from sim.simulate import SimulationResult

FIGURES = {"fig2": "fig2_path.png", "fig3": "fig3_tracking_error.png", "fig4": "fig4_torques.png"}


def write_figures(result: SimulationResult, out_dir: Path) -> list[Path]:
    """Write the three PNGs into ``out_dir``; returns their paths."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    # At most ~2000 points per curve: the 1 ms log is finer than a figure can show.
    k = max(1, len(result.rows) // 2000)
    t, x, xd = result.column("t")[::k], result.block("x")[::k], result.block("xd")[::k]
    e1, tau = result.block("e1")[::k], result.block("tau")[::k]
    label = f"{result.backend}, {result.timing.mode}"
    if result.timing.mode == "sampled":
        label += f" {1 / result.timing.dt:.0f} Hz"
    paths = []

    scenario = result.scenario
    axis_names = ["xyz"[a] for a in getattr(scenario.robot, "task_axes", range(x.shape[1]))]
    m, n = x.shape[1], tau.shape[1]
    kind = "straight-line" if isinstance(scenario.trajectory, Line) else scenario.trajectory_name
    fig = plt.figure(figsize=(6.4, 5.2))
    if m == 3:
        ax = fig.add_subplot(projection="3d")
        ax.set_zlabel(f"{axis_names[2]} [m]")
    else:
        ax = fig.add_subplot()
        ax.set_aspect("equal" if m == 2 else "auto")
    if m == 1:
        ax.plot(t, xd[:, 0], "k--", lw=1.5, label="desired $x_d$")
        ax.plot(t, x[:, 0], "C0", lw=1.2, label="end effector $x$")
        ax.set_xlabel("t [s]")
        ax.set_ylabel(f"{axis_names[0]} [m]")
    else:
        ax.plot(*xd.T, "k--", lw=1.5, label="desired $x_d$")
        ax.plot(*x.T, "C0", lw=1.2, label="end effector $x$")
        ax.scatter(*x[0], color="C3", s=20, label="$x(0)$")
        ax.set_xlabel(f"{axis_names[0]} [m]")
        ax.set_ylabel(f"{axis_names[1]} [m]")
    ax.set_title(f"Fig. 2 — {kind} tracking ({label})")
    ax.legend(loc="upper left", fontsize=8)
    paths.append(_save(fig, out_dir / FIGURES["fig2"]))

    fig, axes = plt.subplots(m, 1, sharex=True, figsize=(6.4, 2.0 * m), squeeze=False)
    for i, ax in enumerate(axes[:, 0]):
        ax.plot(t, 1e3 * e1[:, i], f"C{i}")
        ax.axhline(0, color="0.6", lw=0.6)
        ax.set_ylabel(f"$e_{{1,{axis_names[i]}}}$ [mm]")
        ax.grid(alpha=0.3)
    axes[-1, 0].set_xlabel("t [s]")
    axes[0, 0].set_title(f"Fig. 3 — tracking errors ({label})")
    paths.append(_save(fig, out_dir / FIGURES["fig3"]))

    fig, axes = plt.subplots(n, 1, sharex=True, figsize=(6.4, max(6.0, 1.5 * n)), squeeze=False)
    for i, ax in enumerate(axes[:, 0]):
        ax.plot(t, tau[:, i], f"C{i % 10}", lw=0.8)
        ax.set_ylabel(f"$\\tau_{i + 1}$ [N m]")
        ax.grid(alpha=0.3)
    axes[-1, 0].set_xlabel("t [s]")
    axes[0, 0].set_title(f"Fig. 4 — joint torques ({label})")
    paths.append(_save(fig, out_dir / FIGURES["fig4"]))
    return paths


def _save(fig, path: Path) -> Path:  # noqa: ANN001 (matplotlib figure)
    import matplotlib.pyplot as plt

    # Fixed margins: tight_layout would cost as much as drawing the figure.
    fig.subplots_adjust(left=0.13, right=0.97, top=0.94, bottom=0.08, hspace=0.12)
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path
