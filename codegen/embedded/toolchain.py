"""Compilers, flags and binary tools for the two build targets, and what we read back from
their output (sizes, undefined symbols, call graphs with stack frames, disassembly).

Targets:

- ``cortex-m4``: Debian's ``arm-none-eabi-gcc`` for a Cortex-M4F with its single-precision
  FPU (``-mcpu=cortex-m4 -mthumb -mfloat-abi=hard -mfpu=fpv4-sp-d16``), newlib;
- ``host``: the host's ``gcc`` (``$CC`` overrides it).

Optimisation follows the target and the variant: on the host ``-O2`` for "speed" (loops
written out and blocked), ``-Os`` for "size" (compact loops); on the Cortex-M4 ``-Os`` for
both, which for the speed variant is also the faster level there (``python -m
codegen.bench_embedded``: 17,192 guest instructions per step against 17,552 at -O2, and
1.7 KB less flash). Both build with ``-std=c99``, which in GCC also means
``-ffp-contract=off``: no fused multiply-adds, so the Cortex-M4 and the host round every
float operation identically and their closed loops can be compared (see ``codegen.qemu``).
``-fno-math-errno`` lets ``sqrtf`` compile to the FPU's ``vsqrt.f32`` (errno is never read).
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

#: The Cortex-M4F: Thumb-2, hardware single-precision FPU, hard-float calling convention.
M4_ARCH_FLAGS: tuple[str, ...] = ("-mcpu=cortex-m4", "-mthumb", "-mfloat-abi=hard", "-mfpu=fpv4-sp-d16")

#: -O level per generator variant, on the host.
OPT_FLAGS: dict[str, str] = {"speed": "-O2", "size": "-Os"}

#: -O level per generator variant on the Cortex-M4 (see the module docstring).
M4_OPT_FLAGS: dict[str, str] = {"speed": "-Os", "size": "-Os"}

#: Flags shared by every compilation (library, firmware, host program).
COMMON_FLAGS: tuple[str, ...] = ("-std=c99", "-fno-math-errno", "-ffunction-sections", "-fdata-sections", "-g")

#: Warnings for the project's own C (startup, firmware); generated code gets its own set.
OWN_WARNINGS: tuple[str, ...] = ("-Wall", "-Wextra", "-Werror", "-Wdouble-promotion")

TARGETS = ("host", "cortex-m4")


class ToolchainError(RuntimeError):
    """A compiler or binary tool is missing or failed; the message says which and why."""


@dataclass(frozen=True)
class Toolchain:
    """The programs of one target and the flags its code is compiled with."""

    target: str
    cc: str
    ar: str
    size: str
    nm: str
    objdump: str
    arch_flags: tuple[str, ...]

    @property
    def is_embedded(self) -> bool:
        return self.target == "cortex-m4"

    def cflags(self, variant: str) -> list[str]:
        """Compile flags for code of ``variant`` ("speed" or "size")."""
        if variant not in OPT_FLAGS:
            raise ValueError(f"variant must be one of {tuple(OPT_FLAGS)}, got {variant!r}")
        opt = (M4_OPT_FLAGS if self.is_embedded else OPT_FLAGS)[variant]
        return [*self.arch_flags, opt, *COMMON_FLAGS]


def toolchain(target: str) -> Toolchain:
    """The toolchain for ``target`` ("host" or "cortex-m4"); raises :class:`ToolchainError`
    naming the package to install when a program is missing."""
    if target == "cortex-m4":
        progs = {k: f"arm-none-eabi-{k}" for k in ("gcc", "ar", "size", "nm", "objdump")}
        hint = "apt-get install gcc-arm-none-eabi libnewlib-arm-none-eabi binutils-arm-none-eabi"
        arch = M4_ARCH_FLAGS
    elif target == "host":
        progs = {"gcc": os.environ.get("CC", "gcc"), "ar": "ar", "size": "size", "nm": "nm", "objdump": "objdump"}
        hint = "apt-get install gcc binutils"
        arch = ()
    else:
        raise ValueError(f"target must be one of {TARGETS}, got {target!r}")
    found = {}
    for key, prog in progs.items():
        path = shutil.which(prog)
        if path is None:
            raise ToolchainError(f"{prog} not found; install with: {hint}")
        found[key] = path
    return Toolchain(target, found["gcc"], found["ar"], found["size"], found["nm"], found["objdump"], arch)


def run(cmd: Sequence[str | Path], *, cwd: Path | None = None, timeout: float = 600.0) -> str:
    """Run ``cmd``; return its stdout, raise :class:`ToolchainError` with stderr on failure."""
    args = [str(c) for c in cmd]
    try:
        proc = subprocess.run(args, cwd=cwd, capture_output=True, text=True, timeout=timeout, check=False)
    except subprocess.TimeoutExpired as exc:
        raise ToolchainError(f"{Path(args[0]).name} timed out after {timeout:.0f} s") from exc
    if proc.returncode != 0:
        tail = (proc.stderr or proc.stdout).strip().splitlines()[-30:]
        raise ToolchainError(f"{Path(args[0]).name} failed (exit {proc.returncode}):\n" + "\n".join(tail))
    return proc.stdout


# --- reading binaries ------------------------------------------------------------------


@dataclass(frozen=True)
class SectionSizes:
    """Berkeley sizes [bytes] from ``size``: code + constants, initialised and zeroed data."""

    text: int
    data: int
    bss: int

    @property
    def flash(self) -> int:
        """What occupies flash: code, constants and the initial values of .data."""
        return self.text + self.data

    @property
    def static_ram(self) -> int:
        """Statically allocated RAM: .data and .bss."""
        return self.data + self.bss


def section_sizes(tc: Toolchain, path: Path) -> SectionSizes:
    """Total text/data/bss of an object, archive or executable (``size -t``, last line)."""
    out = run([tc.size, "-t", "--format=berkeley", path])
    total = out.strip().splitlines()[-1].split()
    return SectionSizes(int(total[0]), int(total[1]), int(total[2]))


def undefined_symbols(tc: Toolchain, path: Path) -> set[str]:
    """Symbols ``path`` needs from elsewhere (``nm -u``), without members' own definitions."""
    out = run([tc.nm, "-u", path])
    undefined = {line.split()[-1] for line in out.splitlines() if line.strip().startswith("U ")}
    defined = defined_symbols(tc, path)
    return undefined - defined


def defined_symbols(tc: Toolchain, path: Path) -> set[str]:
    """Global symbols ``path`` defines (``nm --defined-only -g``)."""
    out = run([tc.nm, "--defined-only", "-g", path])
    return {line.split()[-1] for line in out.splitlines() if len(line.split()) >= 3}


def symbol_sizes(tc: Toolchain, path: Path) -> dict[str, int]:
    """Sizes [bytes] of the sized symbols of ``path`` (``nm -S``)."""
    out = run([tc.nm, "-S", "--defined-only", path])
    sizes = {}
    for line in out.splitlines():
        parts = line.split()
        if len(parts) == 4:
            sizes[parts[3]] = int(parts[1], 16)
    return sizes


def disassemble(tc: Toolchain, path: Path, symbol: str) -> list[str]:
    """Instruction mnemonics+operands of function ``symbol`` in ``path``, in address order."""
    out = run([tc.objdump, "-d", f"--disassemble={symbol}", "--no-show-raw-insn", path])
    lines = []
    for line in out.splitlines():
        m = re.match(r"^\s*([0-9a-f]+):\s+(\S.*)$", line)
        if m:
            lines.append(f"{m.group(1)}: {m.group(2).strip()}")
    if not lines:
        raise ToolchainError(f"{symbol} not found in {path}")
    return lines


# --- call graphs (gcc -fcallgraph-info=su) ---------------------------------------------

_NODE = re.compile(r'node: \{ title: "([^"]+)" label: "([^"]*)"')
_EDGE = re.compile(r'edge: \{ sourcename: "([^"]+)" targetname: "([^"]+)"(?: label: "([^"]*)")?')
_FRAME = re.compile(r"(\d+) bytes \((static|dynamic|dynamic,bounded)\)")


@dataclass
class CallGraph:
    """Functions with their own stack frame [bytes] (None: defined elsewhere), and calls
    ``caller -> [(callee, "file:line" or "")]``, merged over every ``.ci`` file."""

    frames: dict[str, int | None]
    calls: dict[str, list[tuple[str, str]]]

    @classmethod
    def read(cls, ci_files: Sequence[Path]) -> CallGraph:
        frames: dict[str, int | None] = {}
        calls: dict[str, list[tuple[str, str]]] = {}
        for ci in ci_files:
            for line in ci.read_text().splitlines():
                if m := _NODE.search(line):
                    frame = _FRAME.search(m.group(2))
                    if frame is not None or m.group(1) not in frames:
                        frames[m.group(1)] = int(frame.group(1)) if frame else None
                elif m := _EDGE.search(line):
                    entry = (m.group(2), m.group(3) or "")
                    if entry not in calls.setdefault(m.group(1), []):
                        calls[m.group(1)].append(entry)
        return cls(frames, calls)

    def worst_stack(self, root: str) -> tuple[int, list[str], set[str]]:
        """Deepest stack [bytes] below and including ``root``, the path that reaches it, and
        the external functions on the way whose frames are unknown (counted as 0)."""
        external: set[str] = set()

        def walk(fn: str, seen: frozenset[str]) -> tuple[int, list[str]]:
            frame = self.frames.get(fn)
            if frame is None:
                external.add(fn)
                frame = 0
            best, best_path = 0, []
            for callee, _ in self.calls.get(fn, []):
                if callee in seen:
                    raise ToolchainError(f"recursion through {callee}: stack depth is unbounded")
                depth, path = walk(callee, seen | {callee})
                if depth > best:
                    best, best_path = depth, path
            return frame + best, [fn, *best_path]

        depth, path = walk(root, frozenset({root}))
        return depth, path, external

    def callers_of(self, symbol: str) -> list[tuple[str, str]]:
        """``(caller, "file:line")`` for every call of ``symbol``."""
        return [(caller, where) for caller, edges in self.calls.items() for callee, where in edges if callee == symbol]
