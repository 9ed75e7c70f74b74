"""``annsym build``: compile the generated controller for the host or an embedded target
(Cortex-M4F, Cortex-M7 with a double-precision FPU, RISC-V rv32imafc).

    annsym build --target cortex-m4 --precision float --variant speed --out build/m4-speed

writes ``libannsym.a`` (the controller alone), ``include/`` (its headers), the closed-loop
program (``firmware.elf`` for the target's QEMU board, or ``closed_loop`` on the host) and
``size.json`` (flash and RAM of the controller); see :mod:`codegen.embedded.build`. The
scenario options (``--robot``, ``--n-hidden``, ``--config``, …; default the paper's) choose
the robot, N_h and the default parameters compiled into ``annsym_params_default``.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from annsym.cli import UserError, add_force_argument, add_scenario_arguments, scenario_from_args
from codegen.embedded.build import PRECISIONS, VARIANTS, build
from codegen.embedded.toolchain import EMBEDDED_OPT_FLAGS, OPT_FLAGS, TARGETS, ToolchainError
from codegen.outdir import claim, out_path


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``annsym build``."""
    parser.add_argument(
        "--target", choices=TARGETS, default="cortex-m4", help=f"one of {', '.join(TARGETS)} (default cortex-m4)"
    )
    parser.add_argument("--precision", choices=PRECISIONS, default="float", help="float (default) or double")
    parser.add_argument(
        "--variant",
        choices=VARIANTS,
        default="speed",
        help="speed: unrolled code (default); size: code with loops. Cortex-M4: speed "
        f"{EMBEDDED_OPT_FLAGS['speed']}, size {EMBEDDED_OPT_FLAGS['size']} (the same on the cortex-m7 and riscv32); "
        f"host: speed {OPT_FLAGS['speed']}, "
        f"size {OPT_FLAGS['size']}",
    )
    parser.add_argument(
        "--out",
        type=out_path,
        default=None,
        metavar="DIR",
        help="output directory (default build/TARGET-PRECISION-VARIANT): a new or empty folder, or one of an earlier "
        "build, whose files this build replaces (no other file is touched)",
    )
    add_force_argument(parser)
    add_scenario_arguments(parser)


def run(args: argparse.Namespace) -> int:
    """Build, then print where everything went and the controller's flash and RAM."""
    scenario = scenario_from_args(args)
    out = args.out if args.out is not None else Path("build") / f"{args.target}-{args.precision}-{args.variant}"
    claim(out, "annsym build", force=args.force, label="--out")  # refused before the work, not after
    try:
        result = build(out, args.target, args.precision, args.variant, scenario=scenario, force=args.force)
    except ToolchainError as exc:
        raise UserError(str(exc)) from exc
    except OSError as exc:
        where = f" {exc.filename}" if exc.filename else ""
        raise UserError(f"--out: cannot write{where}: {exc.strerror or exc}") from exc
    size = result.size
    ram = size["ram"]
    sizes = scenario.sizes  # type: ignore[attr-defined]
    print(f"built {args.target} {args.precision} {args.variant} in {out}/")
    print(
        f"  for {scenario.robot.name} (n = {sizes['n']}, m = {sizes['m']}, p = {sizes['p']}), "  # type: ignore[attr-defined]
        f"N_h = {sizes['N_h']}"
    )
    print(f"  {result.library.name:<14} controller library ({size['compiler']})")
    print(f"  {'include/':<14} " + ", ".join(sorted(p.name for p in result.include_dir.glob("annsym*.h"))))
    print(f"  {result.program.name:<14} closed-loop program")
    print(
        f"  {'size.json':<14} flash {size['flash_bytes']} B; RAM {size['ram_bytes']} B = static {ram['static_bytes']}"
        f" + state {ram['state_bytes']} + params {ram['params_bytes']} + stack {ram['stack_bytes']}"
    )
    return 0
