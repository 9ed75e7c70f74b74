"""The paper's three figures from one run: Fig. 2 (the path: 3-D for m = 3 task axes, planar for
m = 2, against time for m = 1), Fig. 3 (e1, one panel per task axis), Fig. 4 (τ, one per joint).

Importing matplotlib and drawing cost about as much as the 10 s rollout itself, so the command
line starts a figure worker (:func:`prestart`: a Python process that imports matplotlib and
warms it up while the simulation runs); :func:`send_figures` then hands it the (down-sampled)
curves, the caller writes its CSV meanwhile, and the worker draws each figure in a forked
process of its own (:func:`draw_forked`). Without the worker (or if it failed) the figures are
drawn here.
"""

from __future__ import annotations

import importlib.util
import os
import pickle
import subprocess
import sys
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:  # the worker process imports matplotlib only, not the simulation
    from sim.simulate import SimulationResult

FIGURES = {"fig2": "fig2_path.png", "fig3": "fig3_tracking_error.png", "fig4": "fig4_torques.png"}

#: At most this many points per curve: the 1 ms log is finer than a figure can show.
MAX_POINTS = 2000

#: The figures each worker draws: one worker (two compete with the simulation for the cores).
WORKER_FIGURES = (("fig2", "fig3", "fig4"),)

_workers: list[subprocess.Popen] = []

#: the one line printed instead of the figures where matplotlib is not installed (a plain
#: ``pip install annsym``: matplotlib comes with the ``figures`` extra)
FIGURES_SKIPPED = "figures skipped: install annsym[figures]"
_told_skipped = False


def available() -> bool:
    """Whether matplotlib can be imported (without importing it)."""
    return importlib.util.find_spec("matplotlib") is not None


def figures_enabled(requested: bool, *, quiet: bool = False) -> bool:
    """``requested`` and matplotlib installed; where it is not, print :data:`FIGURES_SKIPPED`
    once (unless ``quiet``) and return False, so that the command writes everything else."""
    global _told_skipped
    if not requested:
        return False
    if available():
        return True
    if not (quiet or _told_skipped):
        print(f"annsym: {FIGURES_SKIPPED}", file=sys.stderr)
        _told_skipped = True
    return False


def prestart() -> None:
    """Start the figure workers now (they import matplotlib while the caller simulates); the
    next :func:`write_figures` uses them. Harmless if the figures are never written: a worker
    exits when its input closes, at the latest when this process ends."""
    if _workers or not available():
        return
    root = str(Path(__file__).resolve().parents[1])
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([root, *filter(None, [os.environ.get("PYTHONPATH")])]))
    try:
        for _ in WORKER_FIGURES:
            _workers.append(
                subprocess.Popen(
                    [sys.executable, "-m", "sim.plots"], stdin=subprocess.PIPE, stderr=subprocess.PIPE, env=env
                )
            )
    except OSError:
        _stop_workers()


def prestart_for(argv: list[str]) -> None:
    """:func:`prestart` unless the command line ``argv`` (of ``annsym simulate``) asks for no
    figures or for help: called before the command's modules are imported, so that the worker
    imports matplotlib while this process imports CasADi and builds the scenario."""
    if not any(a in ("--no-figures", "-h", "--help") for a in argv):
        prestart()


def _stop_workers() -> None:
    while _workers:
        w = _workers.pop()
        try:
            w.communicate(b"")
        except OSError:
            w.kill()


def figure_data(result: SimulationResult) -> dict[str, Any]:
    """What the figures show, down-sampled to :data:`MAX_POINTS` per curve (plain arrays and
    strings, so that the worker process receives them by pickle)."""
    import numpy as np

    from annsym.trajectory import Line
    from sim.outputs import SETTLE_TIME_S

    k = max(1, len(result.rows) // MAX_POINTS)
    label = f"{result.backend}, {result.timing.mode}"
    if result.timing.mode == "sampled":
        label += f" {1 / result.timing.dt:.0f} Hz"
    scenario = result.scenario
    x = result.block("x")[::k]
    t = result.column("t")[::k]
    kind = "straight-line" if isinstance(scenario.trajectory, Line) else scenario.trajectory_name
    limits = scenario.runtime_vectors()["tau_max"]
    desc = scenario.robot
    return {
        "t": t,
        "x": x,
        "xd": result.block("xd")[::k],
        "e1": result.block("e1")[::k],
        "tau": result.block("tau")[::k],
        # the torque limits of SPEC §9, drawn in Fig. 4 wherever one is set (None: no limit)
        "tau_max": limits.tolist() if np.isfinite(limits).any() else None,
        "label": label,
        "kind": kind,
        "robot": desc.name,
        "joint_names": list(getattr(desc, "joint_names", ())) or [f"joint {i + 1}" for i in range(desc.n)],
        "joint_units": _effort_units(desc),
        "axis_names": ["xyz"[a] for a in getattr(desc, "task_axes", range(x.shape[1]))],
        "settle": SETTLE_TIME_S,
        **_cycle(scenario, float(t[-1]) if len(t) else 0.0),
    }


def _effort_units(desc: Any) -> list[str]:
    """The unit of each joint's τ: N m, or N for a prismatic joint (URDF chain or DH rows)."""
    if hasattr(desc, "actuated_joints"):
        prismatic = [not j.revolute for j in desc.actuated_joints]
    elif hasattr(desc, "dh"):
        prismatic = [row.prismatic for row in desc.dh[: desc.n]]
    else:
        prismatic = [False] * desc.n
    return ["N" if p else "N m" for p in prismatic]


def _cycle(scenario: Any, end: float) -> dict[str, Any]:
    """The trajectory's cycle (its period, or the length of a sampled one) when the run covers
    less of it: ``cycle_s`` [s] and ``xd_cycle``, the desired path over the whole cycle, so
    that Fig. 2 shows what the run covers against the whole."""
    import numpy as np

    traj = scenario.trajectory
    cycle = getattr(traj, "period", None) or getattr(traj, "duration", None)
    if not isinstance(cycle, int | float) or not end < cycle:
        return {"cycle_s": None, "xd_cycle": None}
    times = np.linspace(0.0, float(cycle), 400)
    f = traj.function().map(len(times))
    return {"cycle_s": float(cycle), "xd_cycle": np.asarray(f(times.reshape(1, -1))[0]).T}


def write_figures(result: SimulationResult, out_dir: Path) -> list[Path]:
    """Write the three PNGs into ``out_dir`` (by the worker of :func:`prestart` if running);
    returns their paths once they are written."""
    return send_figures(result, out_dir)()


def send_figures(result: SimulationResult, out_dir: Path) -> Callable[[], list[Path]]:
    """Hand the figures of ``result`` to the worker of :func:`prestart` and return at once a
    function that waits until the PNGs are in ``out_dir`` and returns their paths: the caller
    writes its CSV meanwhile. Without a running worker the figures are drawn here, on the call
    of that function."""
    data = figure_data(result)
    out_dir = Path(out_dir)
    if len(_workers) != len(WORKER_FIGURES):
        _stop_workers()
        return lambda: draw(data, out_dir)
    workers = list(_workers)
    _workers.clear()
    try:
        for w, which in zip(workers, WORKER_FIGURES, strict=True):
            w.stdin.write(pickle.dumps((data, str(out_dir), which)))  # type: ignore[union-attr]
            w.stdin.close()  # type: ignore[union-attr]
    except OSError:
        return lambda: draw(data, out_dir)

    def wait() -> list[Path]:
        if all(w.wait() == 0 for w in workers):
            return [out_dir / name for name in FIGURES.values()]
        return draw(data, out_dir)  # a worker failed: draw them here (its error went to stderr)

    return wait


def draw(data: dict[str, Any], out_dir: Path, which: tuple[str, ...] = tuple(FIGURES)) -> list[Path]:
    """Draw the figures ``which`` (keys of :data:`FIGURES`) of :func:`figure_data` into ``out_dir``."""
    # Figure and the Agg canvas without pyplot: a third less to import, no global figure state
    from matplotlib.figure import Figure

    paths = []
    if "fig2" in which:
        paths.append(_fig2(Figure, data, out_dir))
    if "fig3" in which:
        paths.append(_fig3(Figure, data, out_dir))
    if "fig4" in which:
        paths.append(_fig4(Figure, data, out_dir))
    return paths


def _covered(data: dict[str, Any]) -> str:
    """A second title line, "the run covers T s of the trajectory's P s cycle (F %)", when the
    run covers part of the cycle."""
    cycle = data.get("cycle_s")
    if not cycle:
        return ""
    end = float(data["t"][-1])
    return f"\nthe run covers {end:g} s of the trajectory's {cycle:g} s cycle ({100 * end / cycle:.0f} %)"


def _fig2(Figure: Any, data: dict[str, Any], out_dir: Path) -> Path:
    t, x, xd = data["t"], data["x"], data["xd"]
    label, kind, axis_names = data["label"], data["kind"], data["axis_names"]
    m = x.shape[1]
    fig = Figure(figsize=(6.4, 5.2))
    if m == 3:
        ax = fig.add_subplot(projection="3d")
        ax.set_zlabel(f"{axis_names[2]} [m]")
    else:
        ax = fig.add_subplot()
        ax.set_aspect("equal" if m == 2 else "auto")
    cycle = data.get("xd_cycle")
    if m == 1:
        ax.plot(t, xd[:, 0], "k--", lw=1.5, label="desired $x_d$")
        ax.plot(t, x[:, 0], "C0", lw=1.2, label="end effector $x$")
        ax.set_xlabel("t [s]")
        ax.set_ylabel(f"{axis_names[0]} [m]")
    else:
        if cycle is not None:
            ax.plot(*cycle.T, color="0.55", ls=":", lw=1.5, label="$x_d$, the whole cycle (not all run)")
        ax.plot(*xd.T, "k--", lw=1.5, label="desired $x_d$" + (" (run)" if cycle is not None else ""))
        ax.plot(*x.T, "C0", lw=1.2, label="end effector $x$")
        ax.scatter(*x[0], color="C3", s=20, label="$x(0)$")
        ax.set_xlabel(f"{axis_names[0]} [m]")
        ax.set_ylabel(f"{axis_names[1]} [m]")
    ax.set_title(f"Fig. 2 — {data['robot']}: {kind} tracking ({label}){_covered(data)}", fontsize=9)
    ax.legend(loc="upper left", fontsize=8)
    return _save(fig, out_dir / FIGURES["fig2"])


def _late(data: dict[str, Any]) -> Any:
    """The rows after the transient (t ≥ settle), or None when fewer than two."""
    late = data["t"] >= data["settle"] - 1e-12
    return late if late.sum() >= 2 else None


def _panels(Figure: Any, rows: int, data: dict[str, Any], height: float) -> tuple[Any, Any, Any]:
    """A figure of ``rows`` panels of the whole run and, when the run extends past the
    transient, a second column of the same signals after it (their own y-limits, so the
    start's peaks hide nothing). Returns (figure, axes, late rows or None)."""
    late = _late(data)
    cols = 1 if late is None else 2
    fig = Figure(figsize=(6.4 if cols == 1 else 10.0, height))
    axes = fig.subplots(rows, cols, sharex="col", squeeze=False)
    return fig, axes, late


def _zoom(ax: Any, t: Any, y: Any, color: str, lw: float) -> None:
    """Plot ``y`` against ``t`` on ``ax`` with y-limits fitted to these values (5 % margin)."""
    ax.plot(t, y, color, lw=lw)
    lo, hi = float(y.min()), float(y.max())
    pad = 0.05 * (hi - lo) or 0.05 * max(abs(hi), 1e-12)
    ax.set_ylim(lo - pad, hi + pad)


def _fig3(Figure: Any, data: dict[str, Any], out_dir: Path) -> Path:
    t, e1, label, axis_names = data["t"], data["e1"], data["label"], data["axis_names"]
    m = e1.shape[1]
    fig, axes, late = _panels(Figure, m, data, max(3.0, 2.0 * m))
    for i in range(m):
        ax = axes[i, 0]
        ax.plot(t, 1e3 * e1[:, i], f"C{i}")
        ax.axhline(0, color="0.6", lw=0.6)
        ax.set_ylabel(f"$e_{{1,{axis_names[i]}}}$ [mm]")
        ax.grid(alpha=0.3)
        if late is not None:
            _zoom(axes[i, 1], t[late], 1e3 * e1[late, i], f"C{i}", 1.0)
            axes[i, 1].grid(alpha=0.3)
    _column_titles(axes, data, late)
    fig.suptitle(f"Fig. 3 — {data['robot']}: tracking errors ({label})", fontsize=10)
    return _save(fig, out_dir / FIGURES["fig3"])


def _column_titles(axes: Any, data: dict[str, Any], late: Any) -> None:
    """ "whole run" / "after the transient" over the columns, t [s] under them."""
    for col in range(axes.shape[1]):
        axes[-1, col].set_xlabel("t [s]")
    if late is not None:
        axes[0, 0].set_title("whole run", fontsize=9)
        axes[0, 1].set_title(f"after the transient, t ≥ {data['settle']:g} s (own scale)", fontsize=9)


def _limit_lines(ax: Any, limit: float, *, keep_scale: bool, legend: bool) -> None:
    """±τ_max on ``ax`` (a finite ``limit`` only); with ``keep_scale`` only where it falls inside
    the panel's y-range (the late panel's scale stays the signal's); with ``legend``, a legend
    saying what the dashed lines are (the top panel only: it would cover data on every one)."""
    if limit == float("inf"):
        return
    lo, hi = ax.get_ylim()
    if keep_scale and not (lo <= limit <= hi or lo <= -limit <= hi):
        return
    for sign in (1, -1):
        ax.axhline(sign * limit, color="0.4", ls="--", lw=0.7, label="$\\pm\\tau_{max}$" if sign > 0 else None)
    if keep_scale:
        ax.set_ylim(lo, hi)
    if legend:
        ax.legend(loc="upper right", fontsize=7)


def _fig4(Figure: Any, data: dict[str, Any], out_dir: Path) -> Path:
    t, tau, label, names = data["t"], data["tau"], data["label"], data["joint_names"]
    n = tau.shape[1]
    fig, axes, late = _panels(Figure, n, data, max(6.0, 1.5 * n))
    limits = data.get("tau_max") or [float("inf")] * n
    for i in range(n):
        ax = axes[i, 0]
        ax.plot(t, tau[:, i], f"C{i % 10}", lw=0.8)
        ax.set_ylabel(f"{names[i]}\n$\\tau$ [{data['joint_units'][i]}]", fontsize=8)  # beside, hiding no data
        if late is not None:
            _zoom(axes[i, 1], t[late], tau[late, i], f"C{i % 10}", 0.8)
        for col in range(axes.shape[1]):
            axes[i, col].grid(alpha=0.3)
            _limit_lines(axes[i, col], limits[i], keep_scale=col > 0, legend=i == 0)
    _column_titles(axes, data, late)
    fig.suptitle(f"Fig. 4 — {data['robot']}: joint torques ({label})", fontsize=10)
    return _save(fig, out_dir / FIGURES["fig4"])


def _save(fig, path: Path) -> Path:  # noqa: ANN001 (matplotlib figure)
    # Fixed margins: tight_layout would cost as much as drawing the figure.
    height = fig.get_figheight()  # 0.6 in for the title lines and 0.55 in for the t axis, whatever the height
    fig.subplots_adjust(left=0.13, right=0.97, top=1.0 - 0.6 / height, bottom=0.55 / height, hspace=0.15, wspace=0.25)
    # zlib level 1: a third faster than the default, the same pixels
    fig.savefig(path, dpi=100, pil_kwargs={"compress_level": 1})
    return path


def draw_forked(data: dict[str, Any], out_dir: Path, which: tuple[str, ...]) -> None:
    """:func:`draw`, one figure per process: each but the last in a forked child (the cores are
    free once the simulation is done; matplotlib is already imported, so a fork costs
    milliseconds). Raises ``RuntimeError`` if a child failed. Without ``os.fork``: in turn."""
    if not hasattr(os, "fork") or len(which) < 2:
        draw(data, out_dir, which)
        return
    children = []
    for key in which[:-1]:
        pid = os.fork()
        if pid == 0:  # the child: draw one figure, exit without the parent's clean-up
            code = 1
            try:
                draw(data, out_dir, (key,))
                code = 0
            finally:
                os._exit(code)
        children.append(pid)
    draw(data, out_dir, which[-1:])
    if any(os.waitpid(pid, 0)[1] != 0 for pid in children):
        raise RuntimeError("a figure process failed")


def _warm_up() -> None:
    """What a first figure loads on first use (the 3-D axes, the fonts, the mathtext parser),
    loaded while the parent simulates: a tiny 3-D figure with a math label, drawn to memory."""
    import io

    import mpl_toolkits.mplot3d  # noqa: F401 (projection="3d")
    from matplotlib.figure import Figure

    fig = Figure(figsize=(1, 1))
    fig.add_subplot(projection="3d").set_title("$x_d$ [m]")
    fig.savefig(io.BytesIO(), dpi=10)


def _serve() -> int:
    """The worker: import matplotlib and warm it up at once, then draw what arrives on stdin
    (nothing: exit)."""
    import matplotlib.backends.backend_agg
    import matplotlib.figure  # noqa: F401 (the imports are the point: done while the parent simulates)

    _warm_up()
    blob = sys.stdin.buffer.read()
    if not blob:
        return 0
    data, out_dir, which = pickle.loads(blob)  # noqa: S301 (from the parent process only)
    draw_forked(data, Path(out_dir), tuple(which))
    return 0


if __name__ == "__main__":
    sys.exit(_serve())
