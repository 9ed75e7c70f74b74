"""The embedded columns of ``annsym bench``: flash, RAM, stack and instructions per step on
each target of :mod:`codegen.embedded.targets` (Cortex-M4F, Cortex-M7, RISC-V rv32imafc).

:func:`embedded_rows` builds the firmware of a scenario (default the paper's) for a target,
precision and each variant, runs a short closed loop on QEMU (``-icount shift=7``, see
:mod:`codegen.qemu`) in each timing regime of :data:`~codegen.regimes.REGIMES` and returns
one dict per variant:

- ``flash_bytes``: text + data of ``libannsym.a`` (the controller alone);
- ``ram_bytes``: static data of the library + ``sizeof(annsym_state)`` +
  ``sizeof(annsym_params)`` + the deepest stack below ``annsym_step`` (work arrays included);
- ``stack_bytes``: that deepest stack: gcc's call graph of the library
  (``-fcallgraph-info=su``) with the C library's functions it calls (``memcpy``,
  ``expf``, ``sinf``, …) walked in the firmware's disassembly — what to reserve;
  ``stack_painted_bytes``: the most any ``annsym_step`` of the runs wrote below its caller's
  stack pointer (painted stack, a lower bound of the need on these runs' inputs);
- ``mcu_insn_per_step``: mean guest instructions per ``annsym_step`` call in the nominal
  regime, from the target's timer calibrated against a loop of known length;
  ``mcu_insn_per_step_projecting``: the mean in the projecting regime (both traces of (29)
  on their bounds, α ≠ 1);
- ``mcu_insn_worst``: the most instructions one call took in any regime (``regimes`` holds
  the mean, minimum and maximum of each);
- ``max_rate_hz``: the highest control rate a 168 MHz core could sustain with the worst
  step using 50 % of the CPU, assuming 1 instruction per cycle (an estimate: divisions,
  square roots and loads take longer; the M7 is dual-issue, which this does not count).

Every call is counted on its own: the firmware reads its timer before and after each
``annsym_step`` and keeps the sum, the minimum and the maximum; under ``-icount shift=7``
a SysTick tick is 1/3.2 instruction and a RISC-V cycle count 1/128, so each count is
resolved to within one instruction (see :mod:`codegen.qemu`).
"""

from __future__ import annotations

import tempfile
from collections.abc import Sequence
from dataclasses import replace
from pathlib import Path

from annsym.scenario import Scenario
from codegen.embedded.targets import DEFAULT_TARGET, embedded_target
from codegen.qemu import REAL_BYTES, build_scenario, firmware, run_firmware, scenario_args, step_cost
from codegen.regimes import REGIMES, regime_table, worst

#: The reference clock of the rate column (a 168 MHz Cortex-M4F; the same for every target).
M4_CLOCK_HZ = 168e6
M4_CPU_SHARE = 0.5
M4_INSN_PER_CYCLE = 1.0

#: The closed loop timed on QEMU: long enough for the adaptive weights to be non-zero and
#: the projections to be exercised, short enough for a benchmark run.
BENCH_DURATION_S = 0.2
#: the closed loop's rate: None, the scenario's sample rate (4 kHz for the paper's; a derived
#: rate for another arm, so the loop measured is the one its defaults make stable)
BENCH_RATE_HZ: float | None = None

#: (target, precision, variants) of ``annsym bench``'s embedded rows: the paper's Cortex-M4F
#: float build in both variants, the Cortex-M7 in double (its FPU's) and float, RISC-V float.
BENCH_BUILDS: tuple[tuple[str, str, tuple[str, ...]], ...] = (
    ("cortex-m4", "float", ("speed", "size")),
    ("cortex-m7", "double", ("speed",)),
    ("cortex-m7", "float", ("speed",)),
    ("riscv32", "float", ("speed",)),
)

#: Column names and headings, in table order.
COLUMNS: dict[str, str] = {
    "target": "target",
    "variant": "variant",
    "precision": "precision",
    "flash_bytes": "flash [B]",
    "ram_bytes": "RAM [B]",
    "stack_bytes": "stack [B]",
    "stack_painted_bytes": "stack painted [B]",
    "mcu_insn_per_step": "MCU insn/step",
    "mcu_insn_per_step_projecting": "MCU insn/step projecting",
    "mcu_insn_worst": "MCU worst step",
    "max_rate_hz": "max rate @168MHz/50% [Hz]",
}


def embedded_rows(
    variants: Sequence[str] = ("speed", "size"),
    precision: str = "float",
    *,
    duration: float = BENCH_DURATION_S,
    rate: float | None = BENCH_RATE_HZ,
    workdir: Path | None = None,
    scenario: Scenario | None = None,
    target: str = DEFAULT_TARGET,
) -> list[dict]:
    """One row per variant with the figures of ``target`` (see the module docstring) of the
    closed loop of ``scenario`` (None: the paper's) with the compiled default parameters of
    its robot and N_h (:func:`codegen.qemu.build_scenario`, as the host rows' tree has)."""
    spec = embedded_target(target)
    scenario = scenario if scenario is not None else Scenario()
    compiled = build_scenario(scenario)
    rate = compiled.params.sample_rate if rate is None else rate
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        base = Path(workdir) if workdir is not None else Path(tmp)
        for variant in variants:
            work = base / f"{target}-{precision}-{variant}"
            fw = firmware(work, variant, precision, scenario, target)
            real_bytes = REAL_BYTES[precision]
            runs, painted = {}, 0
            for regime in REGIMES:
                args = scenario_args(
                    scenario,
                    duration,
                    rate,
                    work / regime.name,
                    duration,
                    params=regime.params(compiled.params),
                    real_bytes=real_bytes,
                )
                args = replace(args, change_params=regime.change_params)
                run = run_firmware(fw.program, args, real_bytes, scenario, target)
                runs[regime.name] = step_cost(fw.program, run, target)
                painted = max(painted, run.stack_painted or 0)
            cost, cost_projecting = runs["nominal"], runs["projecting"]
            regimes = {
                name: {"mean": round(c.mean), "min": round(c.min), "max": round(c.max), "steps": c.steps}
                for name, c in runs.items()
            }
            worst_step = worst({"regimes": regimes})
            rows.append(
                {
                    "target": spec.label,
                    "target_name": target,
                    "variant": variant,
                    "precision": precision,
                    "robot": scenario.robot.name,
                    "N_h": scenario.n_hidden,
                    "flash_bytes": fw.size["flash_bytes"],
                    "ram_bytes": fw.size["ram_bytes"],
                    "ram": dict(fw.size["ram"]),
                    "stack_bytes": fw.size["ram"]["stack_bytes"],
                    "stack_library_bytes": fw.size["stack_library_bytes"],
                    "stack_painted_bytes": painted,
                    "stack_path": fw.size["stack_path"],
                    "mcu_insn_per_step": round(cost.mean),
                    "mcu_insn_per_step_projecting": round(cost_projecting.mean),
                    "mcu_insn_worst": worst_step,
                    "mcu_steps_timed": cost.steps,
                    "mcu_insn_per_tick": cost.calibration.insn_per_tick,
                    "max_rate_hz": round(M4_CLOCK_HZ * M4_INSN_PER_CYCLE * M4_CPU_SHARE / worst_step),
                    "regimes": regimes,
                    "double_symbols": double_symbols(fw.size["undefined_symbols"]) if precision == "float" else [],
                }
            )
    return rows


def double_symbols(undefined: Sequence[str]) -> list[str]:
    """The double-precision runtime symbols among ``undefined`` (see codegen.embedded.symbols)."""
    from codegen.embedded.symbols import is_double_precision

    return sorted(s for s in undefined if is_double_precision(s))


def format_table(rows: Sequence[dict]) -> str:
    """The rows as a plain-text table with the headings of :data:`COLUMNS`."""
    keys = list(COLUMNS)
    cells = [[COLUMNS[k] for k in keys]] + [[f"{r[k]}" for k in keys] for r in rows]
    widths = [max(len(row[i]) for row in cells) for i in range(len(keys))]
    lines = [
        "  ".join(c.rjust(w) if i >= 3 else c.ljust(w) for i, (c, w) in enumerate(zip(row, widths, strict=True)))
        for row in cells
    ]
    lines.insert(1, "  ".join("-" * w for w in widths))
    return "\n".join(lines)


def main(argv: Sequence[str] | None = None) -> int:
    """Print the table (``python -m codegen.bench_embedded [--robot …] [--n-hidden …]``)."""
    import argparse

    from annsym.cli import add_scenario_arguments, scenario_from_args

    parser = argparse.ArgumentParser(prog="python -m codegen.bench_embedded", description=__doc__.splitlines()[0])
    add_scenario_arguments(parser, params=False)
    scenario = scenario_from_args(parser.parse_args(argv))
    print(f"{scenario.description}, N_h = {scenario.n_hidden}")  # type: ignore[attr-defined]
    rows = [
        row
        for target, precision, variants in BENCH_BUILDS
        for row in embedded_rows(variants, precision, scenario=scenario, target=target)  # type: ignore[arg-type]
    ]
    print(format_table(rows))
    print(regime_table(rows))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
