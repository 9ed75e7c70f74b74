"""How well the derived defaults track, arm by arm: the table of the README's "Defaults derived
from the model".

For every arm of :data:`tests.arms.ARMS` (the zoo's): its :func:`annsym.defaults.chain_reach`,
a 4 s sampled run of its derived default scenario (``annsym.Scenario(robot=...)``, nothing
overridden) through ``annsym.simulate``, and the goal of issue 18 — max ‖e1‖ for t ≥ 2 s ≤
0.5 % of the reach, at most 1 % of the samples saturated, the rate at least
:data:`annsym.defaults.RATE_MARGIN` times the coupled sampled-stability limit (SPEC §8)::

    python scripts/defaults_table.py                 # every arm found
    python scripts/defaults_table.py ur5 planar2     # some of them
    python scripts/defaults_table.py --list
    python scripts/defaults_table.py ur10 --config tuned.toml   # gains from annsym tune

Arms of example-robot-data are skipped (with a line saying so) where it is not installed.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import annsym  # noqa: E402
from annsym import defaults  # noqa: E402
from tests.arms import ARMS, robot_source  # noqa: E402

#: the goal (issue 18): max ‖e1‖ after SETTLE_S of a DURATION_S sampled run, relative to the reach
GOAL_REACH_FRACTION = 0.005
DURATION_S = 4.0
SETTLE_S = 2.0
#: at most this fraction of the logged samples may saturate a joint
MAX_SATURATED_FRACTION = 0.01


def load(label: str) -> annsym.RobotModel | None:
    """The model of arm ``label`` of :data:`tests.arms.ARMS` (the zoo's list; None: its URDF is in
    example-robot-data, which is not installed)."""
    source = robot_source(label)
    if source is None:
        return None
    arm = ARMS[label]
    return annsym.load_robot(source, tip=arm.tip, base=arm.base, task_axes=arm.task_axes)


def measure(scenario: annsym.Scenario, duration: float = DURATION_S, settle: float = SETTLE_S) -> dict[str, float]:
    """A sampled run of ``scenario``: max ‖e1‖ for t ≥ ``settle`` [m], the saturated fraction of
    the logged samples, max |τ| [N m], the rate [Hz] and the sampled-stability limit [Hz]."""
    started = time.perf_counter()
    try:
        result = annsym.simulate(scenario, annsym.SimulationConfig(mode="sampled", duration=duration), quiet=True)
        diverged = False
    except annsym.SimulationDivergedError as exc:
        result, diverged = exc.result, True
    t, e1 = result.column("t"), result.block("e1")
    late = t >= settle - 1e-12
    norm = np.sqrt(np.sum(e1[late] ** 2, axis=1)) if late.any() else np.array([math.nan])
    facts = annsym.summary(result)
    return {
        "e1_late": math.nan if diverged else float(np.max(norm)),
        "saturated": float(facts.get("saturated_fraction") or 0.0),
        "tau": float(facts["max_abs_tau"] or math.nan),
        "rate": float(scenario.sample_rate),
        "limit": coupled_limit(scenario),
        "wall": time.perf_counter() - started,
    }


def coupled_limit(scenario: annsym.Scenario) -> float:
    """The sampled-stability limit [Hz] with the coupling of M (:func:`annsym.defaults.coupled_stability_rate`)."""
    p, vec = scenario.params, scenario.runtime_vectors()
    return defaults.coupled_stability_rate(scenario.model, vec["K2"], p.delta_M, p.epsilon, p.k_u)


def verdict(reach: float, row: dict[str, float]) -> bool:
    """The goal of issue 18 for one arm."""
    return (
        math.isfinite(row["e1_late"])
        and row["e1_late"] <= GOAL_REACH_FRACTION * reach
        and row["saturated"] <= MAX_SATURATED_FRACTION
        and row["rate"] >= defaults.RATE_MARGIN * row["limit"] * (1 - 1e-9)
    )


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("arms", nargs="*", help="arm labels (default: all)")
    parser.add_argument("--list", action="store_true", help="list the arms and exit")
    parser.add_argument("--duration", type=float, default=DURATION_S, help="simulated time [s] (default 4)")
    parser.add_argument(
        "--config",
        default=None,
        metavar="FILE.toml",
        help="controller parameters over the derived ones (e.g. annsym tune's output; one arm)",
    )
    args = parser.parse_args(argv)
    known = {label: label for label in ARMS}
    if args.list:
        print("\n".join(known))
        return 0
    unknown = [a for a in args.arms if a not in known]
    if unknown:
        parser.error(f"unknown arms {unknown}; known: {', '.join(known)}")
    chosen = [known[a] for a in args.arms] if args.arms else list(ARMS)
    if args.config and len(chosen) != 1:
        parser.error("--config: give exactly one arm")
    print(
        "| arm | n | reach [m] | max ‖e1‖, t ≥ 2 s [mm] | % of reach | saturated | max abs τ [N m] "
        "| rate / limit (coupled M) [Hz] | goal |"
    )
    print("|---|---|---|---|---|---|---|---|---|")
    failed = 0
    for arm in chosen:
        model = load(arm)
        if model is None:
            print(f"| {arm} | | | skipped: example-robot-data not installed | | | | | |")
            continue
        scenario = annsym.Scenario(robot=model.description)
        if args.config:
            params = annsym.ControllerParams.from_toml(args.config, scenario.params)
            scenario = annsym.Scenario(robot=model.description, params=params)
        reach = defaults.chain_reach(model)
        row = measure(scenario, args.duration)
        ok = verdict(reach, row)
        preset = "K2" not in scenario.derived  # the PUMA: the paper's gains, not the rule's
        failed += not ok and not preset
        goal = "pass" if ok else ("preset: the paper's gains" if preset else "FAIL")
        print(
            f"| {arm} | {model.n} | {reach:.3f} | {1e3 * row['e1_late']:.2f} | "
            f"{100 * row['e1_late'] / reach:.3f} | {100 * row['saturated']:.2f} % | {row['tau']:.1f} | "
            f"{row['rate']:.0f} / {row['limit']:.0f} | {goal} |",
            flush=True,
        )
        print(f"  ({arm}: {row['wall']:.1f} s)", file=sys.stderr)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
