"""``annsym generate``: regenerate the C code (``generated_c/`` by default).

With no options the whole committed tree is written, every variant and precision it holds;
``--precision`` / ``--variant`` restrict the builds; ``--out`` writes elsewhere; ``--check``
regenerates into a temporary directory and fails (status 1) on any difference.
"""

from __future__ import annotations

import argparse
import filecmp
import tempfile
from pathlib import Path

from annsym.registry import VARIANTS
from codegen.generator import COMMAND, DEFAULT_OUT, PRECISIONS, TREE_BUILDS, generate_tree


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--precision", choices=PRECISIONS, help="only the builds of this precision (default: all)")
    parser.add_argument("--variant", choices=VARIANTS, help="only the builds of this variant (default: all)")
    parser.add_argument("--out", type=Path, default=DEFAULT_OUT, help=f"output directory (default: {DEFAULT_OUT})")
    parser.add_argument("--check", action="store_true", help="compare with --out instead of writing it")


def selected_builds(precision: str | None, variant: str | None) -> list[tuple[str, str]]:
    """The tree's builds restricted to ``precision`` / ``variant`` (None = all)."""
    return [(v, p) for v, p in TREE_BUILDS if (precision in (None, p)) and (variant in (None, v))]


def command_line(precision: str | None, variant: str | None) -> str:
    """The command named in the banners (the output directory is not part of it)."""
    parts = [COMMAND]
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


def run(args: argparse.Namespace) -> int:
    builds = selected_builds(args.precision, args.variant)
    command = command_line(args.precision, args.variant)
    if args.check:
        with tempfile.TemporaryDirectory() as tmp:
            generate_tree(Path(tmp), builds, command)
            diff = differences(Path(tmp), args.out)
        for rel in diff:
            print(f"differs: {rel}")
        print("generated C is up to date" if not diff else f"{len(diff)} file(s) differ; run: {command}")
        return 1 if diff else 0
    manifest = generate_tree(args.out, builds, command)
    print(f"wrote {len(manifest['files'])} files to {args.out} (content hash {manifest['content_hash'][:16]})")
    return 0
