"""``annsym generate``: regenerate the C code (``generated_c/`` by default).

With no options the whole committed tree of the paper's scenario is written, every variant and
precision it holds; ``--precision`` / ``--variant`` restrict the builds; ``--out`` writes
elsewhere (a new or empty folder, or one annsym wrote: see :mod:`codegen.outdir`; ``--force``
for another); ``--check`` regenerates into a temporary directory and fails (status 1) on any
difference. ``--robot`` (and the other scenario options) generate another robot's C, which
needs ``--out``: the committed ``generated_c/`` stays the paper's.
"""

from __future__ import annotations

import argparse
import filecmp
import tempfile
from collections.abc import Sequence
from pathlib import Path

from annsym.cli import UserError, add_scenario_arguments, scenario_from_args
from annsym.registry import VARIANTS
from annsym.robots import DEFAULT_ROBOT
from annsym.scenario import Scenario
from codegen.generator import COMMAND, DEFAULT_OUT, PRECISIONS, TREE_BUILDS, generate_tree
from codegen.outdir import MARKER, claim, out_path


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--precision", choices=PRECISIONS, help="only the builds of this precision (default: all)")
    parser.add_argument("--variant", choices=VARIANTS, help="only the builds of this variant (default: all)")
    parser.add_argument(
        "--out",
        type=out_path,
        default=None,
        metavar="DIR",
        help=f"output directory: a new or empty folder, or one annsym generated (default for the paper's scenario: "
        f"{DEFAULT_OUT}); the files of the earlier generation that this one does not write are removed, no other",
    )
    parser.add_argument(
        "--force",
        action="store_true",
        help=f"also write into a folder annsym did not write (no {MARKER}): its files of the generated names are "
        "replaced, every other file is left alone",
    )
    parser.add_argument("--check", action="store_true", help="compare with --out instead of writing it")
    add_scenario_arguments(parser)


def selected_builds(precision: str | None, variant: str | None) -> list[tuple[str, str]]:
    """The tree's builds restricted to ``precision`` / ``variant`` (None = all)."""
    return [(v, p) for v, p in TREE_BUILDS if (precision in (None, p)) and (variant in (None, v))]


def command_line(precision: str | None, variant: str | None, scenario_args: Sequence[str] = ()) -> str:
    """The command named in the banners (the output directory is not part of it)."""
    parts = [COMMAND, *scenario_args]
    if precision:
        parts += ["--precision", precision]
    if variant:
        parts += ["--variant", variant]
    return " ".join(parts)


def differences(a: Path, b: Path) -> list[str]:
    """Relative paths that differ between the trees ``a`` and ``b`` (either side missing
    counts); ignores ``build/`` output."""

    def files(root: Path) -> set[str]:
        return {
            str(p.relative_to(root)) for p in root.rglob("*") if p.is_file() and p.relative_to(root).parts[0] != "build"
        }

    fa, fb = files(a), files(b) if b.is_dir() else set()
    diff = sorted(fa ^ fb)
    diff += sorted(rel for rel in fa & fb if not filecmp.cmp(a / rel, b / rel, shallow=False))
    return diff


def scenario_options(args: argparse.Namespace) -> list[str]:
    """The scenario options given on the command line, as they are named in the banners."""
    out: list[str] = []
    for flag, key, default in (
        ("--robot", "robot", DEFAULT_ROBOT.name),
        ("--tip", "tip", None),
        ("--base", "base", None),
        ("--uncertain", "uncertain", "auto"),
        ("--task-axes", "task_axes", None),
        ("--n-hidden", "n_hidden", None),
        ("--config", "config", None),
        ("--init", "init", None),
        ("--seed", "seed", None),
    ):
        value = getattr(args, key, default)
        if value != default:
            out += [flag, str(value)]
    return out


def run(args: argparse.Namespace) -> int:
    builds = selected_builds(args.precision, args.variant)
    scenario = scenario_from_args(args)
    paper = scenario == Scenario()
    if args.out is None and not paper:
        raise UserError(f"--out: needed for {scenario.robot.name} (generated_c/ holds the paper's scenario)")
    out = args.out if args.out is not None else DEFAULT_OUT
    command = command_line(args.precision, args.variant, scenario_options(args))
    if out.exists() and not out.is_dir():
        raise UserError(f"--out: {out} is not a directory")
    if args.check:
        with tempfile.TemporaryDirectory() as tmp:
            generate_tree(Path(tmp), builds, command, scenario=scenario)
            diff = differences(Path(tmp), out)
        for rel in diff:
            print(f"differs: {rel}")
        print("generated C is up to date" if not diff else f"{len(diff)} file(s) differ; run: {command}")
        return 1 if diff else 0
    claim(out, command, force=args.force, label="--out")  # refused before the work, not after
    manifest = generate_tree(out, builds, command, scenario=scenario, force=args.force)
    print(f"wrote {len(manifest['files'])} files to {out} (content hash {manifest['content_hash'][:16]})")
    derived = ", ".join(scenario.derived)
    if derived:
        print(f"derived from the model of {scenario.robot.name}: {derived}")
    return 0
