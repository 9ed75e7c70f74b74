"""The paper's claims, measured: ``python -m sim.claims [--out DIR] [--quick] [--quiet]``.

Four studies of the paper's continuous laws (Section 3; the claims are about them) on the
paper's scenario, each a figure and a table in ``DIR/claims.md`` (numbers also in
``claims.json``):

(a) "The tracking error can be reduced as small as possible by choosing appropriate K and ε1"
    (after (36)): the ultimate bound of e1 and of e = (e1, e2), measured as their largest norm
    over the last :data:`ULTIMATE_FRACTION` of each run, against K1, K2, ε1 and δ_M1 (one at a
    time about the paper's values), beside the radius √(ε1/λ_min(K)) of the set Σ_e of (36).
(b) The Lyapunov function (30) along the trajectory: of V = V1 + V2 (31a–b) the part a
    simulation knows, ½e1ᵀe1 + ½φ̃ᵀΓ_β⁻¹φ̃ + ½e2ᵀM(q)e2 (φ̃ = φ_J − φ̂_J with the true φ_J of
    the plant); the weight errors W̃1, Ṽ1 need the ideal weights W1*, V1*, which exist only
    in the proof.
(c) Persistent excitation: under a sum of sinusoids (:class:`annsym.trajectory.SumOfSines`,
    the PUMA's trajectory ``sines``) φ̂_J approaches φ_J; on the paper's line driven back and
    forth (one direction of motion) it does not.
(d) Zero (the paper's) against random initial weights V̂1(0): tracking, and how many distinct
    hidden neurons the network has at the end (with zero weights all rows of V̂1 stay equal,
    SPEC §6).
"""

from __future__ import annotations

import argparse
import math
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from annsym import strict_json
from annsym.batch import evaluate
from annsym.scenario import Scenario
from sim.simulate import SimulationConfig, SimulationDivergedError, SimulationResult, simulate

#: The ultimate bound is the largest norm over this last fraction of a run.
ULTIMATE_FRACTION = 0.5

#: (a): the values swept, one parameter at a time about the paper's (K1 = 5, K2 = 50, ε1 = 0.1,
#: δ_M1 = 20). ε1 below 0.025 or δ_M1 above 30 makes the robust term (23) too stiff for the
#: fixed-step RK4 of the continuous form (h·k_u δ_M1²/(ε1 m) > 2.8).
SWEEP: dict[str, tuple[float, ...]] = {
    "K1": (1.25, 2.5, 5.0, 10.0, 20.0),
    "K2": (12.5, 25.0, 50.0, 100.0, 200.0),
    "epsilon": (0.4, 0.2, 0.1, 0.05, 0.025),
    "delta_M": (5.0, 10.0, 20.0, 30.0),
}
QUICK_SWEEP: dict[str, tuple[float, ...]] = {"K1": (2.5, 5.0, 10.0), "epsilon": (0.4, 0.1, 0.025)}

#: (c): the excitation runs' length [s] (φ̂_J moves slowly: Γ_β = 2 and e1 of millimetres).
EXCITATION_DURATION, QUICK_EXCITATION_DURATION = 60.0, 10.0

FIGURES = {
    "gains": "fig_claims_gains.png",
    "lyapunov": "fig_claims_lyapunov.png",
    "excitation": "fig_claims_excitation.png",
    "init": "fig_claims_init.png",
}


def _gain(value: float | tuple[float, ...]) -> float:
    return float(min(value)) if isinstance(value, tuple) else float(value)


def bound_36(scenario: Scenario) -> float:
    """Radius √(ε1/λ_min(K)) [m-ish: e mixes m and rad/s] of the set Σ_e of (36), K = diag(K1, K2)."""
    p = scenario.params
    return math.sqrt(p.epsilon / min(_gain(p.K1), _gain(p.K2)))


def ultimate(result: SimulationResult) -> tuple[float, float]:
    """(max ‖e1‖ [m], max ‖e‖) over the last :data:`ULTIMATE_FRACTION` of the run."""
    t = result.column("t")
    late = t >= t[-1] * (1 - ULTIMATE_FRACTION)
    e1, e2 = result.block("e1")[late], result.block("e2")[late]
    return float(np.max(np.linalg.norm(e1, axis=1))), float(
        np.max(np.hypot(np.linalg.norm(e1, axis=1), np.linalg.norm(e2, axis=1)))
    )


def lyapunov_known(result: SimulationResult) -> dict[str, np.ndarray]:
    """The known terms of (30)–(31) per log row: ``V_e1`` = ½‖e1‖², ``V_phi`` = ½φ̃ᵀΓ_β⁻¹φ̃,
    ``V_e2`` = ½e2ᵀM(q)e2 and their sum ``V_known`` (J = m², kg m²/s² = J)."""
    scenario = result.scenario
    robot = scenario.model
    e1, e2, q = result.block("e1"), result.block("e2"), result.block("q")
    phi_tilde = robot.phi_true - result.block("phi_hat")
    gamma_beta = np.asarray(scenario.params.runtime_vectors(scenario.robot)["gamma_beta"], dtype=float).ravel()
    M = evaluate(robot.mass_matrix, q)[0]
    out = {
        "V_e1": 0.5 * np.sum(e1 * e1, axis=1),
        "V_phi": 0.5 * np.sum(phi_tilde**2 / gamma_beta, axis=1),
        "V_e2": 0.5 * np.einsum("ki,kij,kj->k", e2, M, e2),
    }
    out["V_known"] = out["V_e1"] + out["V_phi"] + out["V_e2"]
    return out


def distinct_neurons(V: np.ndarray, rtol: float = 1e-9) -> int:
    """How many distinct rows V̂1 has (rows equal to ``rtol`` of the largest entry count once)."""
    scale = max(float(np.max(np.abs(V))), 1e-300)
    rows: list[np.ndarray] = []
    for row in V:
        if not any(np.max(np.abs(row - r)) <= rtol * scale for r in rows):
            rows.append(row)
    return len(rows)


@dataclass
class Claims:
    """What :func:`measure` found; ``runs`` keeps the runs the figures draw."""

    sweep: list[dict[str, Any]]
    lyapunov: dict[str, Any]
    excitation: dict[str, dict[str, Any]]
    init: dict[str, dict[str, Any]]
    runs: dict[str, SimulationResult]


def _run(scenario: Scenario, duration: float) -> SimulationResult | None:
    try:
        return simulate(scenario, SimulationConfig(duration=duration), quiet=True, warn=False)
    except SimulationDivergedError:
        return None


def _run_or_fail(scenario: Scenario, duration: float, what: str) -> SimulationResult:
    result = _run(scenario, duration)
    if result is None:
        raise RuntimeError(f"{what} diverged")
    return result


def measure(scenario: Scenario | None = None, *, quick: bool = False, quiet: bool = False) -> Claims:
    """Run the four studies on ``scenario`` (None: the paper's; (c) needs its robot's ``sines``
    and ``line-back-and-forth`` trajectories). ``quick``: fewer sweep values and a 10 s
    excitation (for tests); a progress bar on a terminal unless ``quiet``."""
    from codegen.progress import progress

    base = scenario if scenario is not None else Scenario()
    sweep_values = QUICK_SWEEP if quick else SWEEP
    excite_s = QUICK_EXCITATION_DURATION if quick else EXCITATION_DURATION
    duration = 10.0
    n_runs = sum(len(v) for v in sweep_values.values()) + 2 + 2
    with progress(n_runs, "paper's claims", "run", quiet=quiet) as bar:
        sweep = []
        for name, values in sweep_values.items():
            for value in values:
                case = base.with_params(**{name: value})
                result = _run(case, duration)
                e1_u, e_u = ultimate(result) if result is not None else (math.inf, math.inf)
                sweep.append(
                    {
                        "parameter": name,
                        "value": value,
                        "ultimate_e1": e1_u,
                        "ultimate_e": e_u,
                        "radius_36": bound_36(case),
                    }
                )
                bar.update(1)
        runs: dict[str, SimulationResult] = {}
        excitation = {}
        for name in ("sines", "line-back-and-forth"):
            result = _run_or_fail(base.with_values(trajectory=name), excite_s, f"the {name} run")
            runs[name] = result
            phi_err = _phi_error(result)
            excitation[name] = {
                "duration": excite_s,
                "phi_error_start": float(phi_err[0]),
                "phi_error_end": float(phi_err[-1]),
                "ratio": float(phi_err[-1] / phi_err[0]),
                "max_e1_after_1s": float(np.max(result.column("e1_norm")[result.column("t") >= 1.0])),
            }
            bar.update(1)
        init = {}
        for name in ("zero", "random"):
            result = _run_or_fail(base.with_params(init=name), duration, f"the {name}-weights run")
            runs[f"init_{name}"] = result
            t = result.column("t")
            init[name] = {
                "max_e1_after_1s": float(np.max(result.column("e1_norm")[t >= 1.0])),
                "rms_e1_after_1s": float(np.sqrt(np.mean(result.column("e1_norm")[t >= 1.0] ** 2))),
                "distinct_neurons": distinct_neurons(result.final_state["V"]),
                "n_hidden": base.params.N_h,
            }
            bar.update(1)
    paper = runs["init_zero"]
    ly = lyapunov_known(paper)
    e_norm = np.hypot(paper.column("e1_norm"), paper.column("e2_norm"))
    t = paper.column("t")
    radius = bound_36(base)
    inside = t >= 1.0
    lyapunov = {
        "V_known_start": float(ly["V_known"][0]),
        "V_known_end": float(ly["V_known"][-1]),
        "V_known_max_after_1s": float(np.max(ly["V_known"][inside])),
        "radius_36": radius,
        "max_e_after_1s": float(np.max(e_norm[inside])),
        "fraction_inside_after_1s": float(np.mean(e_norm[inside] <= radius)),
    }
    return Claims(sweep, lyapunov, excitation, init, runs)


# --- report -----------------------------------------------------------------------------------
def report(claims: Claims) -> str:
    """The markdown tables of ``claims.md``."""
    lines = ["# The paper's claims, measured", "", "## (a) Ultimate bounds against the gains", ""]
    lines += [
        "| parameter | value | max ‖e1‖, last half [mm] | max ‖e‖, last half | radius of (36) |",
        "|---|---|---|---|---|",
    ]
    for row in claims.sweep:
        lines.append(
            f"| {row['parameter']} | {row['value']:g} | {1e3 * row['ultimate_e1']:.3f} | "
            f"{row['ultimate_e']:.4f} | {row['radius_36']:.4f} |"
        )
    ly = claims.lyapunov
    lines += [
        "",
        "## (b) The Lyapunov function (30) along the paper's run",
        "",
        f"Known part ½‖e1‖² + ½φ̃ᵀΓ_β⁻¹φ̃ + ½e2ᵀMe2: {ly['V_known_start']:.4g} at t = 0, at most "
        f"{ly['V_known_max_after_1s']:.4g} after 1 s, {ly['V_known_end']:.4g} at the end. ‖e‖ after 1 s: at most "
        f"{ly['max_e_after_1s']:.4g} against the radius {ly['radius_36']:.4g} of (36) "
        f"({100 * ly['fraction_inside_after_1s']:.1f} % of the rows inside).",
        "",
        "## (c) Persistent excitation",
        "",
        "| reference | duration [s] | ‖φ̃_J‖ start → end [m] | ratio | max ‖e1‖ after 1 s [mm] |",
        "|---|---|---|---|---|",
    ]
    for name, row in claims.excitation.items():
        lines.append(
            f"| {name} | {row['duration']:g} | {row['phi_error_start']:.4f} → {row['phi_error_end']:.4f} | "
            f"{row['ratio']:.3f} | {1e3 * row['max_e1_after_1s']:.3f} |"
        )
    lines += [
        "",
        "## (d) Initial weights",
        "",
        "| V̂1(0) | max ‖e1‖ after 1 s [mm] | RMS ‖e1‖ after 1 s [mm] | distinct hidden neurons at the end |",
        "|---|---|---|---|",
    ]
    for name, row in claims.init.items():
        lines.append(
            f"| {name} | {1e3 * row['max_e1_after_1s']:.3f} | {1e3 * row['rms_e1_after_1s']:.3f} | "
            f"{row['distinct_neurons']} of {row['n_hidden']} |"
        )
    return "\n".join(lines) + "\n"


def write_figures(claims: Claims, out: Path) -> list[Path]:
    """The four figures of :data:`FIGURES` into ``out``."""
    from matplotlib.figure import Figure
    from matplotlib.ticker import NullFormatter

    paths = []
    fig = Figure(figsize=(9.0, 6.5))
    names = list(dict.fromkeys(row["parameter"] for row in claims.sweep))
    axes = fig.subplots(math.ceil(len(names) / 2), 2, squeeze=False).ravel()
    for ax, name in zip(axes, names, strict=False):
        rows = [r for r in claims.sweep if r["parameter"] == name]
        v = [r["value"] for r in rows]
        ax.loglog(v, [r["ultimate_e"] for r in rows], "o-", label="max ‖e‖, last half")
        ax.loglog(v, [r["ultimate_e1"] for r in rows], "s-", label="max ‖e1‖ [m], last half")
        ax.loglog(v, [r["radius_36"] for r in rows], "k--", label="radius of (36)")
        ax.set_xlabel(name)
        ax.xaxis.set_minor_formatter(NullFormatter())  # the swept values carry the labels
        ax.set_xticks(v, [f"{x:g}" for x in v])
        ax.grid(alpha=0.3, which="both")
    for ax in axes[len(names) :]:
        ax.set_visible(False)
    axes[0].legend(fontsize=7)
    fig.suptitle("(a) ultimate bounds against the gains (continuous laws, 10 s)")
    paths.append(_save(fig, out / FIGURES["gains"]))

    paper = claims.runs["init_zero"]
    ly = lyapunov_known(paper)
    t = paper.column("t")
    fig = Figure(figsize=(7.0, 6.0))
    ax1, ax2 = fig.subplots(2, 1, sharex=True)
    for key, label in (("V_known", "known part of V"), ("V_e1", "½‖e1‖²"), ("V_phi", "½φ̃ᵀΓβ⁻¹φ̃"), ("V_e2", "½e2ᵀMe2")):
        ax1.semilogy(t, np.maximum(ly[key], 1e-300), label=label, lw=1.0)
    ax1.set_ylabel("[J]")
    ax1.legend(fontsize=7)
    ax1.grid(alpha=0.3)
    ax2.semilogy(t, np.hypot(paper.column("e1_norm"), paper.column("e2_norm")), label="‖e‖ = ‖(e1, e2)‖")
    ax2.axhline(claims.lyapunov["radius_36"], color="k", ls="--", label="radius of (36)")
    ax2.set_xlabel("t [s]")
    ax2.legend(fontsize=7)
    ax2.grid(alpha=0.3)
    fig.suptitle("(b) the Lyapunov function (30) along the paper's run")
    paths.append(_save(fig, out / FIGURES["lyapunov"]))

    runs = claims.runs
    curves = {name: (runs[name].column("t"), _phi_error(runs[name]), name, "linear") for name in claims.excitation}
    title = "(c) persistent excitation: φ̂_J approaches φ_J under the sum of sinusoids"
    fig = _time_plot(curves, "‖φ_J − φ̂_J‖ [m]", title)
    paths.append(_save(fig, out / FIGURES["excitation"]))
    curves = {}
    for name in claims.init:
        r = claims.runs[f"init_{name}"]
        curves[name] = (r.column("t"), r.column("e1_norm"), f"V̂1(0) {name}", "log")
    fig = _time_plot(curves, "‖e1‖ [m]", "(d) zero against random initial weights")
    paths.append(_save(fig, out / FIGURES["init"]))
    return paths


def _phi_error(result: SimulationResult) -> np.ndarray:
    return np.linalg.norm(result.scenario.model.phi_true - result.block("phi_hat"), axis=1)


def _time_plot(curves: dict[str, tuple[np.ndarray, np.ndarray, str, str]], ylabel: str, title: str) -> Any:
    """One axes of curves against t: name -> (t [s], y, label, "linear" or "log")."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(7.0, 4.2))
    ax = fig.subplots()
    for t, y, label, scale in curves.values():
        (ax.semilogy if scale == "log" else ax.plot)(t, y, label=label, lw=1.0)
    ax.set_xlabel("t [s]")
    ax.set_ylabel(ylabel)
    ax.grid(alpha=0.3)
    ax.legend()
    ax.set_title(title, fontsize=10)
    return fig


def _save(fig: Any, path: Path) -> Path:
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    return path


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m sim.claims", description=__doc__.splitlines()[0])
    p.add_argument(
        "--out", type=Path, default=Path("out/claims"), metavar="DIR", help="output folder (default out/claims)"
    )
    p.add_argument("--quick", action="store_true", help="fewer sweep values and a 10 s excitation (a minute less)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    args = p.parse_args(argv)
    from annsym.cli import UserError

    try:
        return _write(args)
    except UserError as exc:
        print(f"{p.prog}: error: {exc}", file=sys.stderr)
        return 2


def _write(args: argparse.Namespace) -> int:
    from annsym.cli import staged_dir

    with staged_dir(args.out, "python -m sim.claims") as tmp:  # a bad --out is refused before the work
        claims = measure(quick=args.quick, quiet=args.quiet)
        (tmp / "claims.md").write_text(report(claims))
        data = {
            "sweep": claims.sweep,
            "lyapunov": claims.lyapunov,
            "excitation": claims.excitation,
            "init": claims.init,
        }
        strict_json.write(tmp / "claims.json", data)
        write_figures(claims, tmp)
    print(report(claims))
    print(f"wrote {args.out}/claims.md, claims.json and {len(FIGURES)} figures")
    return 0


if __name__ == "__main__":
    sys.exit(main())
