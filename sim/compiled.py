"""Compile CasADi Functions to shared libraries once, and load them with ``casadi.external``.

The cache key is computed *without* building the Function: it hashes the CasADi version,
the compiler command, the source of the ``annsym`` package (which determines every
expression) and a description of the structural choices (mode, step, sizes, trajectory,
...). A cached library is loaded directly, so a second run neither rebuilds the symbolic
graph nor recompiles. Libraries live in ``$ANNSYM_CACHE`` (default ``~/.cache/annsym``), which
is bounded (:func:`codegen.cache.trim`, least recently used first).
Without a C compiler the Function is evaluated interpreted (slow), with a warning.
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import sys
import tempfile
from collections.abc import Callable
from pathlib import Path

import casadi as ca

from codegen.cache import cache_dir as shared_cache_dir
from codegen.cache import source_digest as shared_source_digest
from codegen.cache import touch, trim
from codegen.compile import CompileError, run_compiler

#: The simulation library is only ever loaded on the machine that built it. Without semantic
#: interposition gcc may inline CasADi's small helpers (casadi_copy, casadi_fill, ...) rather
#: than call them through the PLT of the shared library: a third off the rollout's time.
CFLAGS = ("-O3", "-march=native", "-fno-semantic-interposition", "-fPIC", "-shared")


def cache_dir() -> Path:
    """Where compiled artefacts live (created on demand): ``$ANNSYM_CACHE``."""
    return shared_cache_dir()


def source_digest() -> str:
    """SHA-256 over the ``annsym`` package's sources (which determine every expression)."""
    return shared_source_digest("annsym")


def compiler() -> str | None:
    return shutil.which(os.environ.get("CC", "gcc")) or shutil.which("cc")


def cache_key(name: str, spec: dict) -> str:
    blob = json.dumps(
        {
            "name": name,
            "spec": spec,
            "casadi": ca.__version__,
            "cflags": CFLAGS,
            "cc": compiler(),
            "src": source_digest(),
        },
        sort_keys=True,
    )
    return hashlib.sha256(blob.encode()).hexdigest()[:24]


def compiled(
    name: str, spec: dict, build: Callable[[], ca.Function], *, quiet: bool = False
) -> tuple[ca.Function, bool]:
    """The Function ``build()`` (whose name must be ``name``) compiled and loaded.

    ``spec`` must capture every structural choice that ``build`` depends on besides the
    ``annsym`` sources. Returns (function, was_cached).
    """
    cc = compiler()
    if cc is None:
        print("annsym: no C compiler found; evaluating interpreted (slow)", file=sys.stderr)
        return build(), False
    lib = cache_dir() / f"{name}_{cache_key(name, spec)}.so"
    if lib.exists():
        touch(lib)  # least recently used goes first when the cache is full
        return ca.external(name, str(lib)), True
    fn = build()
    if fn.name() != name:
        raise ValueError(f"built Function is named {fn.name()!r}, expected {name!r}")
    if not quiet:
        print(f"annsym: compiling {name} (once; cached in {lib.parent})", file=sys.stderr)
    with tempfile.TemporaryDirectory() as tmp:
        cg = ca.CodeGenerator(f"{name}.c", {"with_header": False})
        cg.add(fn)
        cg.generate(f"{tmp}/")
        partial = lib.with_suffix(f".{os.getpid()}.tmp")
        try:
            run_compiler([*CFLAGS, str(Path(tmp) / f"{name}.c"), "-o", str(partial), "-lm"], cc)
        except CompileError:
            partial.unlink(missing_ok=True)  # a half-written library of a full disk
            raise
        partial.replace(lib)  # atomic: a concurrent run never loads a half-written file
    trim(keep=lib)
    return ca.external(name, str(lib)), False
