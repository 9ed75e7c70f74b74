"""The paper's three figures from one run: Fig. 2 (3-D path), Fig. 3 (e1), Fig. 4 (τ)."""

from __future__ import annotations

from pathlib import Path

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

    fig = plt.figure(figsize=(6.4, 5.2))
    ax = fig.add_subplot(projection="3d")
    ax.plot(*xd.T, "k--", lw=1.5, label="desired $x_d$")
    ax.plot(*x.T, "C0", lw=1.2, label="end effector $x$")
    ax.scatter(*x[0], color="C3", s=20, label="$x(0)$")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_zlabel("z [m]")
    ax.set_title(f"Fig. 2 — straight-line tracking ({label})")
    ax.legend(loc="upper left", fontsize=8)
    paths.append(_save(fig, out_dir / FIGURES["fig2"]))

    fig, axes = plt.subplots(3, 1, sharex=True, figsize=(6.4, 6.0))
    for i, ax in enumerate(axes):
        ax.plot(t, 1e3 * e1[:, i], f"C{i}")
        ax.axhline(0, color="0.6", lw=0.6)
        ax.set_ylabel(f"$e_{{1,{'xyz'[i]}}}$ [mm]")
        ax.grid(alpha=0.3)
    axes[-1].set_xlabel("t [s]")
    axes[0].set_title(f"Fig. 3 — tracking errors ({label})")
    paths.append(_save(fig, out_dir / FIGURES["fig3"]))

    fig, axes = plt.subplots(3, 1, sharex=True, figsize=(6.4, 6.0))
    for i, ax in enumerate(axes):
        ax.plot(t, tau[:, i], f"C{i}", lw=0.8)
        ax.set_ylabel(f"$\\tau_{i + 1}$ [N m]")
        ax.grid(alpha=0.3)
    axes[-1].set_xlabel("t [s]")
    axes[0].set_title(f"Fig. 4 — joint torques ({label})")
    paths.append(_save(fig, out_dir / FIGURES["fig4"]))
    return paths


def _save(fig, path: Path) -> Path:  # noqa: ANN001 (matplotlib figure)
    import matplotlib.pyplot as plt

    # Fixed margins: tight_layout would cost as much as drawing the figure.
    fig.subplots_adjust(left=0.13, right=0.97, top=0.94, bottom=0.08, hspace=0.12)
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path
