"""The ``annsym`` command line: one thin dispatcher over the subcommands.

Each subcommand lives with the code it drives and provides ``add_arguments(parser)`` and
``run(args) -> int``; they are imported only when used, so ``annsym verify`` does not pay
for the compiler tool chain and vice versa. Errors that a user can fix are printed as one
line (``annsym: error: ...``) with exit status 2; ``--debug`` shows the traceback.
"""

from __future__ import annotations

import argparse
import importlib
import os
import signal
import subprocess
import sys
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path

#: subcommand -> a light module whose ``prestart_for(argv)`` runs before the subcommand's module
#: is imported: helper processes that start early (the figure worker of ``simulate``)
PRESTART = {"simulate": "sim.plots"}

#: subcommand -> (module, one-line help)
SUBCOMMANDS: dict[str, tuple[str, str]] = {
    "verify": ("annsym.verify", "check the symbolic robot model and print a table"),
    "simulate": ("sim.cli", "simulate the closed loop (the paper's Section 5 by default)"),
    "generate": ("codegen.cli", "regenerate the C code in generated_c/"),
    "build": ("codegen.build_cli", "compile the generated C for the host or a Cortex-M4"),
    "bench": ("codegen.bench", "measure speed, size and memory of the generated C"),
    "run": ("sim.main_job", "the main job: generate, simulate, compare C with Python, report"),
    "cache": ("codegen.cache_cli", "show (--info) or empty (--clear) the cache of compiled artefacts"),
    "study": ("study.cli", "Monte-Carlo samples or a grid sweep over an uncertainty set (local or Dask)"),
    "tune": ("study.tune", "gains minimising the p95 tracking error over an uncertainty set (writes a --config)"),
}


class UserError(Exception):
    """An error caused by the user's input; printed as one line without a traceback."""


def add_scenario_arguments(p: argparse.ArgumentParser, *, params: bool = True) -> None:
    """The options that choose a :class:`annsym.scenario.Scenario`, shared by every command:
    the robot (``--robot``, ``--tip``, ``--base``, ``--uncertain``, ``--task-axes``),
    ``--n-hidden`` and, with ``params``, the controller parameters (``--config``, ``--init``,
    ``--seed``)."""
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
    add_task_axes_argument(g)
    g.add_argument("--n-hidden", type=int, default=None, metavar="N", help="hidden neurons N_h (default: 60)")
    add_limit_arguments(p)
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
        g.add_argument(
            "--seed",
            type=int,
            default=None,
            metavar="N",
            help="seed (>= 0) of --init random's V1(0); only with --init random (default 0)",
        )


def add_limit_arguments(p: argparse.ArgumentParser) -> None:
    """``--max-memory-gb`` and ``--max-hours``: the limits of the work a command's settings ask
    for, estimated before any work (:mod:`annsym.budget`)."""
    from annsym import budget

    g = p.add_argument_group("limits (the work the settings ask for is estimated before any work)")
    g.add_argument(
        "--max-memory-gb",
        type=float,
        default=None,
        metavar="GB",
        help=f"refuse a run whose memory estimate exceeds GB (default ${{ANNSYM_MAX_MEMORY_GB}} or "
        f"{budget.DEFAULT_MAX_MEMORY_GB:g})",
    )
    g.add_argument(
        "--max-hours",
        type=float,
        default=None,
        metavar="H",
        help=f"refuse a run whose time estimate exceeds H hours (default ${{ANNSYM_MAX_HOURS}} or "
        f"{budget.DEFAULT_MAX_HOURS:g})",
    )


def limits_from_args(args: argparse.Namespace) -> object:
    """The :class:`annsym.budget.Limits` of ``--max-memory-gb``, ``--max-hours`` and the
    environment; a bad value is :class:`UserError`."""
    from annsym import budget

    for option in ("max_memory_gb", "max_hours"):
        value = getattr(args, option, None)
        if value is not None and not (value > 0 and value != float("inf")):
            raise UserError(f"--{option.replace('_', '-')}: must be a number > 0, got {value!r}")
    try:
        return budget.Limits.from_env(getattr(args, "max_memory_gb", None), getattr(args, "max_hours", None))
    except budget.BudgetError as exc:
        raise UserError(str(exc)) from exc


def check_build(desc: object, n_hidden: int | None, limits: object) -> None:
    """Refuse (:class:`UserError`) a robot and N_h whose symbolic build is estimated past
    ``limits`` (:func:`annsym.budget.build`; without ``n_hidden``, the chain's dynamics only)."""
    from annsym import budget

    n, m, p = desc.n, desc.m, desc.p  # type: ignore[attr-defined]
    estimate = budget.chain(n) if n_hidden is None else budget.build(n, m, p, n_hidden)
    try:
        budget.check(estimate, limits, f"building the model of {n} joints" if n_hidden is None else "this build")
    except budget.BudgetError as exc:
        message = str(exc)
        if message.startswith("N_h:"):
            message = "--n-hidden (N_h):" + message.removeprefix("N_h:")
        elif message.startswith("joints:"):
            message = f"--robot ({n} joints):" + message.removeprefix("joints:")
        raise UserError(message) from exc


def add_task_axes_argument(g: argparse._ActionsContainer) -> None:
    """``--task-axes``: the tip-position axes of the base frame (robot files and URDFs)."""
    g.add_argument(
        "--task-axes",
        default=None,
        metavar="AXES",
        help="tip-position axes of the base frame, e.g. xz (default: xyz; for an arm whose joint axes are all "
        "parallel, the plane it moves in)",
    )


def scenario_from_args(args: argparse.Namespace, sensing: dict[str, object] | None = None, **fields: object) -> object:
    """The :class:`annsym.scenario.Scenario` the options of :func:`add_scenario_arguments`
    describe, with ``fields`` (Scenario fields) on top; its sensing model is the ``[sensing]``
    table of ``--config`` with the keys of ``sensing`` (options of ``annsym simulate``) over
    it. Bad input raises :class:`UserError`."""
    from annsym.params import ControllerParams, ParameterError
    from annsym.robots import load_robot
    from annsym.scenario import Scenario, ScenarioError
    from annsym.sensing import SensingError, SensingModel

    uncertain = args.uncertain
    if uncertain not in ("auto", "all"):
        uncertain = [u.strip() for u in uncertain.split(",") if u.strip()]
    try:
        robot = load_robot(
            args.robot, tip=args.tip, base=args.base, uncertain=uncertain, task_axes=getattr(args, "task_axes", None)
        )
        desc = robot.description
        limits = limits_from_args(args)
        check_build(desc, None, limits)
        config = getattr(args, "config", None)
        try:
            table = SensingModel.from_toml(config, desc) if config else None
            if table is not None or sensing:
                fields["sensing"] = SensingModel.from_mapping(sensing or {}, desc, table)
        except SensingError as exc:
            if str(exc).startswith("config"):
                raise UserError(str(exc)) from exc
            key, _, rest = str(exc).partition(":")
            option = "--sensing" if key == "preset" else "--" + key.replace("_", "-")
            raise UserError(f"{option}:{rest}") from exc
        except (OSError, ValueError):
            pass  # an unreadable or invalid file: ControllerParams.from_toml says why, below
        default = Scenario(robot=desc, **fields)  # the robot's own (preset or derived) parameters
        params = ControllerParams.from_toml(config, default.params) if config else default.params
        for option, key, value in (
            ("--n-hidden", "N_h", args.n_hidden),
            ("--init", "init", getattr(args, "init", None)),
            ("--seed", "seed", getattr(args, "seed", None)),
        ):
            if value is not None:
                try:
                    params = params.with_values(**{key: value})
                except ParameterError as exc:
                    raise UserError(f"{option}: {str(exc).removeprefix(key + ': ')}") from exc
        check_build(desc, params.N_h, limits)
        if getattr(args, "seed", None) is not None and params.init != "random":
            raise UserError('--seed: only used with --init random (or init = "random" in --config)')
        if params == default.params:
            return default
        return Scenario(robot=desc, params=params, **fields)
    except (ParameterError, ScenarioError) as exc:
        raise UserError(str(exc)) from exc


def add_force_argument(p: argparse.ArgumentParser) -> None:
    """``--force``: write into an output folder annsym did not write (:mod:`codegen.outdir`)."""
    p.add_argument(
        "--force",
        action="store_true",
        help="also write into a folder annsym did not write (no .annsym-output marker) or that holds another "
        "run: files of the names this command writes are replaced, every other file is left alone",
    )


@contextmanager
def staged_dir(
    path: Path,
    command: str,
    *,
    option: str = "--out",
    force: bool = False,
    identity: str | None = None,
) -> Iterator[Path]:
    """A fresh staging folder to write one run of ``command`` (e.g. ``annsym simulate``) into;
    when the block ends normally (or by a handled divergence inside it) its files are moved into
    ``path`` and the files of the earlier run that this one did not write are removed, so the
    folder holds one run's complete set. On an exception ``path`` is untouched and no empty
    folder is left. ``path`` must be new, empty or written by ``command`` (its marker), else it
    is refused unless ``force`` (:func:`codegen.outdir.staged`); no file annsym did not write is
    ever removed. Errors are :class:`UserError` naming ``option``."""
    from codegen.outdir import OutputFolderError, staged

    try:
        with staged(path, command, force=force, label=option, identity=identity) as tmp:
            yield tmp
    except OutputFolderError as exc:
        raise UserError(str(exc)) from exc


def build_parser() -> tuple[argparse.ArgumentParser, dict[str, argparse.ArgumentParser]]:
    parser = argparse.ArgumentParser(prog="annsym", description=__doc__.splitlines()[0])
    parser.add_argument("--debug", action="store_true", help="show tracebacks on errors")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    subparsers = {}
    for name, (_, help_text) in SUBCOMMANDS.items():
        subparsers[name] = sub.add_parser(name, help=help_text, description=help_text)
        # also after the command (``annsym build ... --debug``); SUPPRESS: not given here
        # leaves the value of ``annsym --debug build`` alone
        subparsers[name].add_argument(
            "--debug", action="store_true", default=argparse.SUPPRESS, help="show tracebacks on errors"
        )
    return parser, subparsers


def main(argv: Sequence[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    parser, subparsers = build_parser()
    command = next((a for a in argv if not a.startswith("-")), None)
    module = None
    if command in PRESTART:
        importlib.import_module(PRESTART[command]).prestart_for(argv)
    if command in SUBCOMMANDS:
        module = importlib.import_module(SUBCOMMANDS[command][0])
        module.add_arguments(subparsers[command])
    args = parser.parse_args(argv)
    if module is None:
        parser.print_help()
        return 2
    from codegen.compile import CompileError  # a failed compiler is one line, like a user error

    previous = _terminate_as_exception()
    try:
        return int(module.run(args) or 0)
    except KeyboardInterrupt:
        print("annsym: interrupted", file=sys.stderr)
        return 130
    except Terminated:
        print("annsym: terminated", file=sys.stderr)
        return 143
    except (UserError, ValueError, OSError, CompileError, subprocess.CalledProcessError) as exc:
        if args.debug:
            raise
        if isinstance(exc, subprocess.CalledProcessError):
            message = one_line(describe_process_error(exc))
        else:
            message = describe_os_error(exc) if isinstance(exc, OSError) else one_line(exc)
        print(f"annsym: error: {message}", file=sys.stderr)
        return 2
    finally:
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)


class Terminated(BaseException):
    """SIGTERM, raised in the main thread so that a command cleans up as on Ctrl-C (a study
    kills its engines, staged output folders are removed) before the exit status 143."""


def _terminate_as_exception() -> object | None:
    """Make SIGTERM raise :class:`Terminated` in the main thread; returns the handler it
    replaced (None when not in the main thread, where handlers cannot be set)."""
    import threading

    if threading.current_thread() is not threading.main_thread():
        return None

    def handler(signum: int, frame: object) -> None:
        raise Terminated

    return signal.signal(signal.SIGTERM, handler)


def describe_process_error(exc: subprocess.CalledProcessError) -> str:
    """A failed helper program (a compiler, a built executable) as the message of
    :func:`codegen.compile.compiler_failure`: its command, exit status and first error."""
    from codegen.compile import compiler_failure

    output = exc.stderr or exc.output or ""
    if isinstance(output, bytes):
        output = output.decode("utf-8", "replace")
    cmd = [exc.cmd] if isinstance(exc.cmd, str | os.PathLike) else list(exc.cmd)
    return compiler_failure(cmd, exc.returncode, output)


def describe_os_error(exc: OSError) -> str:
    """An OSError as one line naming its file, and ``ANNSYM_CACHE`` when the file is in the
    cache (rather than a bare "[Errno 2] No such file or directory")."""
    if exc.filename is None or exc.strerror is None:
        return one_line(exc)
    path = Path(exc.filename)
    from codegen.cache import CacheError, cache_root

    try:
        root = cache_root()
    except CacheError:
        return f"{path}: {exc.strerror}"
    if path == root or root in path.parents:
        return f"ANNSYM_CACHE: cannot use {path}: {exc.strerror}"
    return f"{path}: {exc.strerror}"


def one_line(exc: BaseException) -> str:
    """The message of ``exc`` as one line: its first line, with a pointer to ``--debug``
    when there is more (a compiler's output, a program's last lines)."""
    lines = [ln.rstrip() for ln in str(exc).strip().splitlines() if ln.strip()] or [type(exc).__name__]
    more = " (more with --debug)" if len(lines) > 1 else ""
    return lines[0].rstrip(":") + more


if __name__ == "__main__":
    # run as ``python -m annsym.cli``: dispatch through the importable module, so that the
    # subcommands' UserError is the class main() catches
    from annsym import cli

    sys.exit(cli.main())
