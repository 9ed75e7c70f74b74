"""Compiling the generated C on the host with the system compiler (gcc by default).

One job: turn source files into objects, executables or shared libraries, cached by a
content hash of the sources, headers, compiler and flags, so repeated runs (tests, the
simulate CLI) do not rebuild the 700 kB plant file every time.
"""

from __future__ import annotations

import hashlib
import os
import re
import shutil
import subprocess
from collections.abc import Sequence
from pathlib import Path

#: flags of the project's own C: strict, and what the issue prescribes for the host build
STRICT_FLAGS = ("-std=c99", "-pedantic", "-Wall", "-Wextra", "-Werror")
#: optimisation of the host build
OPT_FLAGS = ("-O2",)


class CompileError(RuntimeError):
    """The compiler failed. The first line of the message names the compiler, the file it was
    compiling and its first error (what the command line prints); the full command and the
    compiler's output follow on the next lines."""


def first_error(output: str) -> str:
    """The first line of a compiler's ``output`` that reports an error (gcc: "error:", the
    linker: "cannot", "No space"), else its first non-empty line, else "no output"."""
    lines = [ln.strip() for ln in output.splitlines() if ln.strip()]
    for line in lines:
        if re.search(r"\b(error|fatal|cannot|No space|Permission denied|Read-only)\b", line, re.IGNORECASE):
            return line
    return lines[0] if lines else "no output"


def compiler_failure(cmd: Sequence[str | Path], returncode: int, output: str) -> str:
    """The message of a failed compiler run: one line naming the program, the source file
    (the last ``.c``/``.o`` argument) and its first error, then the full command and output."""
    args = [str(c) for c in cmd]
    sources = [a for a in args[1:] if a.endswith((".c", ".s", ".S"))] or [a for a in args[1:] if a.endswith(".o")]
    what = f" on {Path(sources[-1]).name}" if sources else ""
    status = f"exit {returncode}" if returncode >= 0 else f"signal {-returncode}"
    head = f"{args[0]} failed{what} ({status}): {first_error(output)}"
    return f"{head}\ncommand: {' '.join(args)}\n{output.rstrip()}"


def compiler() -> str:
    """The C compiler: ``$CC`` or gcc."""
    return os.environ.get("CC", "gcc")


def _digest(paths: Sequence[Path], extra: Sequence[str]) -> str:
    h = hashlib.sha256()
    for item in extra:
        h.update(item.encode() + b"\0")
    for path in paths:
        h.update(str(path.name).encode() + b"\0" + path.read_bytes() + b"\0")
    return h.hexdigest()[:20]


def _headers(include_dirs: Sequence[Path]) -> list[Path]:
    return sorted(p for d in include_dirs for p in Path(d).glob("*.h"))


def run_compiler(args: Sequence[str], cc: str | None = None) -> None:
    """Run the compiler ``cc`` (default :func:`compiler`) with ``args``; raise
    :class:`CompileError` on failure."""
    cmd = [cc or compiler(), *args]
    try:
        proc = subprocess.run(cmd, capture_output=True, text=True, check=False)
    except OSError as exc:  # not executable, or not a program at all
        raise CompileError(f"C compiler {cmd[0]} cannot be run: {exc.strerror or exc}") from exc
    if proc.returncode != 0:
        raise CompileError(compiler_failure(cmd, proc.returncode, proc.stdout + proc.stderr))


def compile_object(
    source: Path, out_dir: Path, include_dirs: Sequence[Path] = (), flags: Sequence[str] = STRICT_FLAGS + OPT_FLAGS
) -> Path:
    """``source`` compiled to an object in ``out_dir`` (reused when nothing changed)."""
    include_dirs = [Path(d) for d in include_dirs]
    key = _digest([Path(source), *_headers(include_dirs)], [compiler(), *flags])
    obj = Path(out_dir) / f"{Path(source).stem}-{key}.o"
    if not obj.is_file():
        obj.parent.mkdir(parents=True, exist_ok=True)
        tmp = obj.with_suffix(f".tmp{os.getpid()}.o")
        run_compiler([*flags, *(f"-I{d}" for d in include_dirs), "-c", str(source), "-o", str(tmp)])
        tmp.replace(obj)
    return obj


def link(
    objects: Sequence[Path], output: Path, flags: Sequence[str] = OPT_FLAGS, libs: Sequence[str] = ("-lm",)
) -> Path:
    """Link ``objects`` into ``output`` (an executable, or a shared library with -shared)."""
    output.parent.mkdir(parents=True, exist_ok=True)
    tmp = output.with_name(f"{output.name}.tmp{os.getpid()}")
    run_compiler([*flags, "-o", str(tmp), *map(str, objects), *libs])
    tmp.replace(output)
    return output


def example_sources(tree: Path, build: str) -> tuple[list[Path], list[Path]]:
    """(sources, include dirs) of the closed-loop example of ``build`` in the tree ``tree``."""
    host = tree / "host"
    ctl = tree / build
    if not (ctl / "annsym.h").is_file():
        raise FileNotFoundError(f"{ctl} holds no generated build (annsym.h missing)")
    sources = [host / "annsym_example.c", host / "annsym_plant.c", host / "annsym_plant_casadi.c"]
    sources += [ctl / "annsym.c", ctl / "annsym_controller_casadi.c"]
    return sources, [ctl, host]


def build_example(
    tree: Path,
    build: str,
    work_dir: Path,
    flags: Sequence[str] = STRICT_FLAGS + OPT_FLAGS,
    link_flags: Sequence[str] = OPT_FLAGS,
) -> Path:
    """The closed-loop example of ``build`` (e.g. "speed_double") of ``tree``, built in
    ``work_dir``; returns the executable (cached by content)."""
    sources, includes = example_sources(tree, build)
    objects = []
    for src in sources:
        inc = includes if src.parent == tree / "host" and src.name == "annsym_example.c" else [src.parent]
        objects.append(compile_object(src, work_dir / "obj" / src.parent.name, inc, flags))
    key = _digest(objects, [compiler(), *link_flags])
    exe = work_dir / f"annsym_example_{build}-{key}"
    if not exe.is_file():
        link(objects, exe, link_flags)
    return exe


def compile_tree(
    tree: Path, out_dir: Path, flags: Sequence[str] = STRICT_FLAGS + OPT_FLAGS, workers: int = 2
) -> dict[Path, Path]:
    """Every .c of a generated ``tree`` compiled (``workers`` in parallel) into ``out_dir``;
    relative source path -> object. Float builds add -Wdouble-promotion -Wfloat-conversion;
    the example is compiled against the first build directory that exists."""
    from concurrent.futures import ThreadPoolExecutor

    tree = Path(tree)
    sources = sorted(p.relative_to(tree) for p in tree.rglob("*.c") if "build" not in p.relative_to(tree).parts)
    first_build = next(p.parent for p in sorted(tree.glob("*/annsym.h")))

    def one(rel: Path) -> Path:
        src = tree / rel
        extra = ["-Wdouble-promotion", "-Wfloat-conversion"] if rel.parts[0].endswith("_float") else []
        includes = [src.parent] + ([first_build] if rel.name == "annsym_example.c" else [])
        return compile_object(src, Path(out_dir) / rel.parent, includes, [*flags, *extra])

    # the largest files first, so that the workers finish together
    order = sorted(sources, key=lambda rel: -(tree / rel).stat().st_size)
    with ThreadPoolExecutor(max_workers=max(1, workers)) as pool:
        objects = dict(zip(order, pool.map(one, order), strict=True))
    return {rel: objects[rel] for rel in sources}


def have_compiler() -> bool:
    return shutil.which(compiler()) is not None


__all__ = [
    "OPT_FLAGS",
    "STRICT_FLAGS",
    "CompileError",
    "build_example",
    "compile_object",
    "compile_tree",
    "compiler",
    "compiler_failure",
    "example_sources",
    "first_error",
    "have_compiler",
    "link",
    "run_compiler",
]
