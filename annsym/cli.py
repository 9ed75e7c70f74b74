"""The ``annsym`` command line: one thin dispatcher over the subcommands.

Each subcommand lives with the code it drives and provides ``add_arguments(parser)`` and
``run(args) -> int``; they are imported only when used, so ``annsym verify`` does not pay
for the compiler tool chain and vice versa. Errors that a user can fix are printed as one
line (``annsym: error: ...``) with exit status 2; ``--debug`` shows the traceback.
"""

from __future__ import annotations

import argparse
import fnmatch
import importlib
import os
import shutil
import sys
import tempfile
from collections.abc import Iterable, Iterator, Sequence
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
        if getattr(args, "seed", None) is not None and params.init != "random":
            raise UserError('--seed: only used with --init random (or init = "random" in --config)')
        if params == default.params:
            return default
        return Scenario(robot=desc, params=params, **fields)
    except (ParameterError, ScenarioError) as exc:
        raise UserError(str(exc)) from exc


@contextmanager
def staged_dir(
    path: Path,
    allowed: Iterable[str] = (),
    *,
    option: str = "--out",
    keep: Iterable[str] = (),
) -> Iterator[Path]:
    """A fresh temporary sibling of ``path`` to write one run's outputs into; when the block
    ends (normally, or by a handled divergence inside it) the sibling replaces ``path``, so the
    folder always holds one run's complete set: no empty folder after a failed run, no old
    figures beside a new CSV. On an exception the sibling is removed and ``path`` is untouched.

    ``path`` must be a new folder, an empty one, or one holding only names matching
    ``allowed`` (glob patterns: an earlier run's outputs), so that a mistyped ``--out`` never
    replaces a folder of other files; entries of ``keep`` present in the old folder and not
    written by this run are carried over. Errors are :class:`UserError` naming ``option``."""
    path = Path(path)
    allowed = tuple(allowed)
    if path.exists() and not path.is_dir():
        raise UserError(f"{option}: {path} is not a directory")
    if path.is_dir():
        try:
            names = sorted(p.name for p in path.iterdir())
        except OSError as exc:
            raise UserError(f"{option}: cannot read {path}: {exc.strerror or exc}") from exc
        foreign = [n for n in names if not any(fnmatch.fnmatchcase(n, pat) for pat in allowed)]
        if foreign:
            shown = ", ".join(foreign[:5]) + (", ..." if len(foreign) > 5 else "")
            raise UserError(
                f"{option}: {path} holds files this command does not write ({shown}); "
                "choose a new or empty folder, or one of an earlier run"
            )
    parent = path.absolute().parent
    try:
        parent.mkdir(parents=True, exist_ok=True)
        tmp = Path(tempfile.mkdtemp(prefix=f".{path.name}.", suffix=".partial", dir=parent))
        umask = os.umask(0)
        os.umask(umask)
        tmp.chmod(0o777 & ~umask)
    except OSError as exc:
        raise UserError(f"{option}: cannot write to {path}: {exc.strerror or exc}") from exc
    try:
        yield tmp
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    old = None
    try:
        if path.is_dir():
            for name in keep:
                if (path / name).exists() and not (tmp / name).exists():
                    os.rename(path / name, tmp / name)
            old = tmp.with_suffix(".old")
            os.rename(path, old)
        os.rename(tmp, path)
    except OSError as exc:
        if old is not None and not path.exists():
            os.rename(old, path)
        shutil.rmtree(tmp, ignore_errors=True)
        raise UserError(f"{option}: cannot replace {path}: {exc.strerror or exc}") from exc
    if old is not None:
        shutil.rmtree(old, ignore_errors=True)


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
    if command in PRESTART:
        importlib.import_module(PRESTART[command]).prestart_for(argv)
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
        message = describe_os_error(exc) if isinstance(exc, OSError) else one_line(exc)
        print(f"annsym: error: {message}", file=sys.stderr)
        return 2


def describe_os_error(exc: OSError) -> str:
    """An OSError as one line naming its file, and ``ANNSYM_CACHE`` when the file is in the
    cache (rather than a bare "[Errno 2] No such file or directory")."""
    if exc.filename is None or exc.strerror is None:
        return one_line(exc)
    path = Path(exc.filename)
    from codegen.cache import cache_root

    root = cache_root()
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
