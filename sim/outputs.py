"""What a simulation writes: ``trajectory.csv`` and ``summary.json`` (figures: sim.plots)."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

import annsym
from annsym import strict_json
from annsym.closed_loop import PLANT_STEP
from annsym.scenario import Scenario
from sim.simulate import SimulationResult

__all__ = ["metrics_window", "read_csv", "summary", "tracking_line", "write_csv", "write_summary"]

#: Tracking metrics are taken after the initial transient of Section 5.
SETTLE_TIME_S = 1.0
#: A window t ≥ SETTLE_TIME_S shorter than this [s] (as long as the transient it follows) is
#: too short to judge the steady state: the summary and the report say so **(choice)**.
MIN_WINDOW_S = SETTLE_TIME_S


def metrics_window(t: np.ndarray) -> dict[str, Any]:
    """The window the tracking metrics ``*_after_1s`` cover: t ≥ SETTLE_TIME_S up to the last
    row [s], its number of rows, and whether it is shorter than MIN_WINDOW_S (``too_short``,
    with a ``note`` saying why)."""
    end = float(t[-1]) if len(t) else 0.0
    rows = int(np.sum(t >= SETTLE_TIME_S - 1e-12))
    length = max(0.0, end - SETTLE_TIME_S) if rows else 0.0
    out: dict[str, Any] = {
        "name": f"t >= {SETTLE_TIME_S:g} s",
        "start_s": SETTLE_TIME_S,
        "end_s": end,
        "length_s": length,
        "rows": rows,
        "too_short": length < MIN_WINDOW_S - 1e-9,
    }
    if out["too_short"]:
        out["note"] = (
            f"the run ends at t = {end:g} s: the window t >= {SETTLE_TIME_S:g} s covers {length:g} s "
            f"({rows} row{'s' if rows != 1 else ''}), less than the {MIN_WINDOW_S:g} s needed to judge the steady state"
        )
    return out


def plant_step_facts(scenario: Scenario) -> dict[str, Any]:
    """The plant step rule's numbers (SPEC §7, :func:`annsym.defaults.plant_step_rule`):
    ``bound_s`` [s] (None without friction), ``stiffness_per_s`` λ [1/s], ``safety``, the
    largest friction ``slope`` [N m s/rad], the stiffest ``joint`` alone and its
    ``joint_stiffness_per_s`` [1/s], and ``largest_step_s``, the plant step it bounds [s]."""
    rule = scenario.plant_step_rule()
    bound = rule["bound_s"]
    return rule | {"bound_s": bound if math.isfinite(bound) else None, "largest_step_s": PLANT_STEP}


def summary(result: SimulationResult) -> dict[str, Any]:
    """Scalar facts of one run (SI units). Tracking over the window ``metrics_window`` (t ≥ 1 s,
    :func:`metrics_window`): ``max_abs_e1_after_1s`` the largest |e1_i| over the window and all
    axes (per axis: ``max_abs_e1_after_1s_per_axis``), ``max_norm_e1_after_1s`` the largest
    ‖e1‖, ``rms_e1_after_1s`` the RMS of ‖e1‖; at the last row ``final_e1_norm`` (‖e1‖) and
    ``final_max_abs_e1`` (max_i |e1_i|)."""
    t = result.column("t")
    e1 = result.block("e1")
    tau = result.block("tau")
    late = t >= SETTLE_TIME_S - 1e-12
    e1_late = e1[late] if late.any() else np.empty((0, e1.shape[1]))

    def fin(x: float) -> float | None:
        return float(x) if math.isfinite(x) else None

    timing = result.timing
    out: dict[str, Any] = {
        "annsym_version": annsym.__version__,
        "backend": result.backend,
        "mode": timing.mode,
        "controller_rate_hz": 1.0 / timing.dt if timing.mode == "sampled" else None,
        "integration_step_s": timing.dt / timing.n_sub,
        "plant_step_rule": plant_step_facts(result.scenario),
        "duration_s": float(t[-1]) if len(t) else 0.0,
        "samples_logged": len(t),
        "e1_initial": e1[0].tolist() if len(t) else None,
        "rms_e1_after_1s": fin(np.sqrt(np.mean(np.sum(e1_late**2, axis=1)))) if len(e1_late) else None,
        "max_abs_e1_after_1s": fin(np.max(np.abs(e1_late))) if len(e1_late) else None,
        "max_abs_e1_after_1s_per_axis": np.max(np.abs(e1_late), axis=0).tolist() if len(e1_late) else None,
        "max_norm_e1_after_1s": fin(np.max(np.linalg.norm(e1_late, axis=1))) if len(e1_late) else None,
        "metrics_window": metrics_window(t),
        "final_e1_norm": fin(np.linalg.norm(e1[-1])) if len(t) else None,
        "final_max_abs_e1": fin(np.max(np.abs(e1[-1]))) if len(t) else None,
        "max_abs_tau": fin(np.max(np.abs(tau))) if len(t) else None,
        "max_abs_tau_per_joint": np.max(np.abs(tau), axis=0).tolist() if len(t) else None,
        "max_abs_tau_after_1s_per_joint": np.max(np.abs(tau[late]), axis=0).tolist() if late.any() else None,
        "tau_chatter_after_1s_per_joint": _chatter(t, tau, late),
        "phi_hat_final": result.block("phi_hat")[-1].tolist() if len(t) else None,
        **_saturation(result),
        "max_trace_W": fin(np.max(result.column("trace_W"))) if len(t) else None,
        "max_trace_V": fin(np.max(result.column("trace_V"))) if len(t) else None,
        "wall_time_s": result.wall_time_s,
        "compiled_artefact_cached": result.compile_cached,
        "diverged": result.diverged,
        "simulation": dict(result.config.__dict__),
        "robot": result.scenario.robot.name,
        "trajectory": result.scenario.trajectory_name,
        "disturbance_gain": result.scenario.disturbance_gain,
        "friction": dict(result.scenario.friction.__dict__),
        "derived_defaults": result.scenario.derived_report(),
        **_task_axes(result.scenario.robot),
        "parameters": result.params.to_dict(),
    }
    if result.scenario.sensing.active:  # the simulated sensors (annsym.sensing)
        out["sensing"] = dict(result.scenario.sensing.__dict__) | {"description": result.scenario.sensing.describe()}
    out.update(result.extra)
    return out


def _task_axes(desc: Any) -> dict[str, str]:
    """``task_axes`` (letters of the base axes) and, where the loader chose them for a planar
    chain, ``task_axes_rule`` (why)."""
    out = {"task_axes": "".join("xyz"[k] for k in desc.task_axes)}
    if getattr(desc, "task_axes_rule", ""):
        out["task_axes_rule"] = desc.task_axes_rule
    return out


def _saturation(result: SimulationResult) -> dict[str, Any]:
    """The actuator limits of SPEC §9 [N m, N m/s; None: no limit] and the fraction of the
    logged samples on which they limited τ: any joint, and per joint."""
    sat = result.block("sat")
    vec = result.scenario.runtime_vectors()

    def limits(name: str) -> list[float | None]:
        return [float(v) if math.isfinite(v) else None for v in vec[name]]

    out: dict[str, Any] = {"tau_max": limits("tau_max"), "dtau_max": limits("dtau_max")}
    if len(sat) and sat.shape[1]:
        out["saturated_fraction"] = float(np.mean(np.any(sat != 0, axis=1)))
        out["saturated_fraction_per_joint"] = np.mean(sat != 0, axis=0).tolist()
    else:
        out["saturated_fraction"] = out["saturated_fraction_per_joint"] = None
    return out


def _chatter(t: np.ndarray, tau: np.ndarray, late: np.ndarray) -> list[float] | None:
    """Mean |Δτ| between consecutive log rows after 1 s, per joint [N m]: large values mean
    the sampled loop chatters (a limit cycle of the robust term (23))."""
    if late.sum() < 2:
        return None
    return np.mean(np.abs(np.diff(tau[late], axis=0)), axis=0).tolist()


def write_csv(path: Path, result: SimulationResult) -> None:
    """``trajectory.csv``: header of :func:`annsym.closed_loop.log_columns`, one row per log time,
    12 significant digits (the text of ``numpy.savetxt(fmt="%.12g")``, a third faster)."""
    row = ",".join(["{:.12g}"] * result.rows.shape[1])
    lines = [",".join(result.columns), *(row.format(*r) for r in result.rows.tolist())]
    path.write_text("\n".join(lines) + "\n")


def read_csv(path: Path) -> tuple[list[str], np.ndarray]:
    with open(path) as fh:
        columns = fh.readline().strip().split(",")
    rows = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    return columns, rows


def write_summary(path: Path, data: dict[str, Any]) -> None:
    strict_json.write(path, data)


def tracking_line(data: dict[str, Any]) -> str:
    """One line of a summary's tracking figures [mm], naming the window (and saying when the
    run is too short for it)."""

    def mm(value: float | None) -> str:
        return "–" if value is None else f"{1e3 * value:.3f}"

    window = data["metrics_window"]
    line = (
        f"e1 for {window['name']}: max per axis {mm(data['max_abs_e1_after_1s'])} mm, "
        f"max norm {mm(data['max_norm_e1_after_1s'])} mm; final e1: max per axis "
        f"{mm(data['final_max_abs_e1'])} mm, norm {mm(data['final_e1_norm'])} mm"
    )
    if window["too_short"]:
        line += f" (too short for the window: {window['note']})"
    return line
