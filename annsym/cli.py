"""The ``annsym`` command line: one thin dispatcher over the subcommands.

Each subcommand lives with the code it drives and provides ``add_arguments(parser)`` and
``run(args) -> int``; they are imported only when used, so ``annsym verify`` does not pay
for the compiler tool chain and vice versa. Errors that a user can fix are printed as one
line (``annsym: error: ...``) with exit status 2; ``--debug`` shows the traceback.
"""

from __future__ import annotations

import argparse
import importlib
import sys
from collections.abc import Sequence

#: subcommand -> (module, one-line help)
SUBCOMMANDS: dict[str, tuple[str, str]] = {
    "verify": ("annsym.verify", "check the symbolic robot model and print a table"),
    "simulate": ("sim.cli", "simulate the closed loop (the paper's Section 5 by default)"),
    "generate": ("codegen.cli", "regenerate the C code in generated_c/"),
    "build": ("codegen.build_cli", "compile the generated C for the host or a Cortex-M4"),
    "bench": ("codegen.bench", "measure speed, size and memory of the generated C"),
    "run": ("sim.main_job", "the main job: generate, simulate, compare C with Python, report"),
}


class UserError(Exception):
    """An error caused by the user's input; printed as one line without a traceback."""


def build_parser() -> tuple[argparse.ArgumentParser, dict[str, argparse.ArgumentParser]]:
    parser = argparse.ArgumentParser(prog="annsym", description=__doc__.splitlines()[0])
    parser.add_argument("--debug", action="store_true", help="show tracebacks on errors")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    subparsers = {}
    for name, (_, help_text) in SUBCOMMANDS.items():
        subparsers[name] = sub.add_parser(name, help=help_text, description=help_text)
    return parser, subparsers


def main(argv: Sequence[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    parser, subparsers = build_parser()
    command = next((a for a in argv if not a.startswith("-")), None)
    module = None
    if command in SUBCOMMANDS:
        module = importlib.import_module(SUBCOMMANDS[command][0])
        module.add_arguments(subparsers[command])
    args = parser.parse_args(argv)
    if module is None:
        parser.print_help()
        return 2
    try:
        return int(module.run(args) or 0)
    except KeyboardInterrupt:
        print("annsym: interrupted", file=sys.stderr)
        return 130
    except (UserError, ValueError, OSError) as exc:
        if args.debug:
            raise
        print(f"annsym: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
