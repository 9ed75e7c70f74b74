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
    "cache": ("codegen.cache_cli", "show (--info) or empty (--clear) the cache of compiled artefacts"),
}


class UserError(Exception):
    """An error caused by the user's input; printed as one line without a traceback."""


def add_scenario_arguments(p: argparse.ArgumentParser, *, params: bool = True) -> None:
    """The options that choose a :class:`annsym.scenario.Scenario`, shared by every command:
    the robot (``--robot``, ``--tip``, ``--base``, ``--uncertain``), ``--n-hidden`` and, with
    ``params``, the controller parameters (``--config``, ``--init``, ``--seed``)."""
    from annsym.robots import BUILTIN_ROBOTS, DEFAULT_ROBOT

    g = p.add_argument_group("scenario")
    g.add_argument(
        "--robot",
        default=DEFAULT_ROBOT.name,
        metavar="NAME|FILE",
        help=f"built-in robot ({', '.join(BUILTIN_ROBOTS)}), a robot data file (.toml) or a URDF "
        f"(default: {DEFAULT_ROBOT.name})",
    )
    g.add_argument(
        "--tip", default=None, metavar="LINK", help="URDF: the tip link (needed when the tree has several leaves)"
    )
    g.add_argument("--base", default=None, metavar="LINK", help="URDF: the base link (default: the root)")
    g.add_argument(
        "--uncertain",
        default="auto",
        metavar="NAMES",
        help="URDF: comma-separated uncertain translation components, e.g. elbow.origin.z "
        "(default auto: every one that moves the tip; all: every non-zero one on the chain)",
    )
    g.add_argument("--n-hidden", type=int, default=None, metavar="N", help="hidden neurons N_h (default: 60)")
    if params:
        g.add_argument(
            "--config",
            default=None,
            metavar="FILE.toml",
            help="controller parameters (paper key names) overriding the defaults",
        )
        g.add_argument(
            "--init", choices=("zero", "random"), default=None, help="initial weights: zero (paper) or random V1(0)"
        )
        g.add_argument("--seed", type=int, default=None, help="seed of --init random (default 0)")


def scenario_from_args(args: argparse.Namespace, **fields: object) -> object:
    """The :class:`annsym.scenario.Scenario` the options of :func:`add_scenario_arguments`
    describe, with ``fields`` (Scenario fields) on top; bad input raises :class:`UserError`."""
    from annsym.params import ControllerParams, ParameterError
    from annsym.robots import load_robot
    from annsym.scenario import Scenario, ScenarioError

    uncertain = args.uncertain
    if uncertain not in ("auto", "all"):
        uncertain = [u.strip() for u in uncertain.split(",") if u.strip()]
    try:
        robot = load_robot(args.robot, tip=args.tip, base=args.base, uncertain=uncertain)
        desc = robot.description
        config = getattr(args, "config", None)
        default = Scenario(robot=desc, **fields)  # the robot's own (preset or derived) parameters
        params = ControllerParams.from_toml(config, default.params) if config else default.params
        changes: dict[str, object] = {}
        if args.n_hidden is not None:
            changes["N_h"] = args.n_hidden
        for key in ("init", "seed"):
            if getattr(args, key, None) is not None:
                changes[key] = getattr(args, key)
        if changes:
            params = params.with_values(**changes)
        if params == default.params:
            return default
        return Scenario(robot=desc, params=params, **fields)
    except (ParameterError, ScenarioError) as exc:
        raise UserError(str(exc)) from exc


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
    # run as ``python -m annsym.cli``: dispatch through the importable module, so that the
    # subcommands' UserError is the class main() catches
    from annsym import cli

    sys.exit(cli.main())
