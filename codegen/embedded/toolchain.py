"""Compilers, flags and binary tools for the two build targets, and what we read back from
their output (sizes, undefined symbols, call graphs with stack frames, disassembly).

Targets:

- ``cortex-m4``, ``cortex-m7``, ``riscv32``: the cross compilers of
  :mod:`codegen.embedded.targets` (Debian's ``arm-none-eabi-gcc`` with newlib,
  ``riscv64-unknown-elf-gcc`` with picolibc);
- ``host``: the host's ``gcc`` (``$CC`` overrides it).

Optimisation follows the target and the variant: on the host ``-O2`` for "speed" (loops
written out and blocked), ``-Os`` for "size" (compact loops); on the embedded targets ``-Os``
for both, which for the speed variant is also the faster level on the Cortex-M4 (``python -m
codegen.bench_embedded``: 17,192 guest instructions per step against 17,552 at -O2, and
1.7 KB less flash). Both build with ``-std=c99``, which in GCC also means
``-ffp-contract=off``: no fused multiply-adds, so the embedded targets and the host round
every float operation identically and their closed loops can be compared (see
``codegen.qemu``; the generated sources switch contraction off themselves too).
``-fno-math-errno`` lets ``sqrtf`` compile to the FPU's square root (errno is never read).
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

from codegen.compile import compiler_failure
from codegen.embedded.targets import TARGETS as EMBEDDED_TARGETS

#: The Cortex-M4F: Thumb-2, hardware single-precision FPU, hard-float calling convention.
M4_ARCH_FLAGS: tuple[str, ...] = EMBEDDED_TARGETS["cortex-m4"].arch_flags

#: -O level per generator variant, on the host.
OPT_FLAGS: dict[str, str] = {"speed": "-O2", "size": "-Os"}

#: -O level per generator variant on the embedded targets (see the module docstring).
EMBEDDED_OPT_FLAGS: dict[str, str] = {"speed": "-Os", "size": "-Os"}

#: Flags shared by every compilation (library, firmware, host program).
COMMON_FLAGS: tuple[str, ...] = ("-std=c99", "-fno-math-errno", "-ffunction-sections", "-fdata-sections", "-g")

#: Warnings for the project's own C (startup, firmware); generated code gets its own set.
OWN_WARNINGS: tuple[str, ...] = ("-Wall", "-Wextra", "-Werror", "-Wdouble-promotion")

TARGETS = ("host", *EMBEDDED_TARGETS)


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
        return self.target != "host"

    def cflags(self, variant: str) -> list[str]:
        """Compile flags for code of ``variant`` ("speed" or "size")."""
        if variant not in OPT_FLAGS:
            raise ValueError(f"variant must be one of {tuple(OPT_FLAGS)}, got {variant!r}")
        opt = (EMBEDDED_OPT_FLAGS if self.is_embedded else OPT_FLAGS)[variant]
        return [*self.arch_flags, opt, *COMMON_FLAGS]


def toolchain(target: str) -> Toolchain:
    """The toolchain for ``target`` (one of :data:`TARGETS`); raises :class:`ToolchainError`
    naming the package to install when a program is missing."""
    if target in EMBEDDED_TARGETS:
        spec = EMBEDDED_TARGETS[target]
        progs = {k: f"{spec.tools}{k}" for k in ("gcc", "ar", "size", "nm", "objdump")}
        hint = spec.install
        arch = spec.arch_flags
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
    except OSError as exc:  # not executable, or not a program at all
        raise ToolchainError(f"{args[0]} cannot be run: {exc.strerror or exc}") from exc
    except subprocess.TimeoutExpired as exc:
        raise ToolchainError(f"{Path(args[0]).name} timed out after {timeout:.0f} s") from exc
    if proc.returncode != 0:
        tail = "\n".join((proc.stderr or proc.stdout).strip().splitlines()[-30:])
        raise ToolchainError(compiler_failure(args, proc.returncode, tail))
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

    def worst_stack(
        self, root: str, external_depths: Mapping[str, int] | None = None
    ) -> tuple[int, list[str], set[str]]:
        """Deepest stack [bytes] below and including ``root``, the path that reaches it, and
        the external functions on the way whose frames are unknown (counted as 0).
        ``external_depths``: the whole depth (own frame and callees) of functions defined
        elsewhere, e.g. from :func:`program_stack_depths`."""
        external: set[str] = set()
        known = dict(external_depths or {})

        def walk(fn: str, seen: frozenset[str]) -> tuple[int, list[str]]:
            frame = self.frames.get(fn)
            if frame is None and fn in known:
                return known[fn], [fn]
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


# --- stack frames from the disassembly of a linked program -------------------------------

_FUNCTION = re.compile(r"^[0-9a-f]+ <([^>]+)>:$")
_INSN = re.compile(r"^\s*[0-9a-f]+:\s+(\S+)\s*(.*)$")
_TARGET = re.compile(r"<([^>+]+)(?:\+0x[0-9a-f]+)?>")
#: ARM Thumb-2 (push/stmdb sp!/vpush with a register list, sub sp by an immediate) and
#: RISC-V (addi sp,sp,-N) stack allocations; calls and tail calls by their mnemonics.
_REGLIST = re.compile(r"\{([^}]*)\}")
_ARM_SUB_SP = re.compile(r"^sub(?:w|\.w)?$")
_CALLS = {"bl", "b", "b.w", "b.n", "jal", "j", "call", "tail"}
#: conditional branches (Thumb-2 b<cond>[.n|.w], RISC-V b<cond>[z]): a target in another
#: function is a conditional tail call
_CONDITIONS = "eq|ne|cs|cc|hs|lo|mi|pl|vs|vc|hi|ls|ge|lt|gt|le|eqz|nez|ltz|gez|gtz|lez|ltu|geu"
_BRANCH = re.compile(rf"^b(?:{_CONDITIONS})(?:\.n|\.w)?$")
#: RISC-V -msave-restore millicode (libgcc's save-restore.S): ``jal t0, __riscv_save_N``
#: pushes the callee-saved registers for the caller; on RV32 it allocates at most 64 bytes
#: (twelve registers and ra, rounded to the 16-byte stack alignment).
RISCV_SAVE_PREFIX = "__riscv_save_"
RISCV_SAVE_MAX_BYTES = 64


def _reglist_bytes(operands: str) -> int:
    """Bytes a push of the register list in ``operands`` stores (core and s registers 4,
    d registers 8)."""
    m = _REGLIST.search(operands)
    if m is None:
        raise ToolchainError(f"no register list in {operands!r}")
    total = 0
    for item in m.group(1).split(","):
        item = item.strip()
        width = 8 if item.startswith("d") else 4
        if "-" in item:
            lo, hi = (int(re.sub(r"\D", "", r)) for r in item.split("-"))
            total += width * (hi - lo + 1)
        else:
            total += width
    return total


def stack_allocation(mnemonic: str, operands: str) -> int | None:
    """Bytes one instruction allocates on the stack (0: none); None: an amount not known
    from the instruction (a register operand)."""
    ops = operands.replace(" ", "")
    if mnemonic in ("push", "push.w") or (mnemonic in ("stmdb", "stmdb.w") and ops.startswith("sp!")):
        return _reglist_bytes(operands)
    if mnemonic == "vpush" or (mnemonic == "vstmdb" and ops.startswith("sp!")):
        return _reglist_bytes(operands)
    if _ARM_SUB_SP.match(mnemonic) and (ops.startswith("sp,#") or ops.startswith("sp,sp,#")):
        return int(re.search(r"#(-?\d+)", ops).group(1))  # type: ignore[union-attr]
    if mnemonic in ("add", "addi", "c.addi16sp", "c.addi") and re.fullmatch(r"sp,sp,-?(0x)?[0-9a-f]+", ops):
        value = int(ops.split(",")[-1], 0)  # RISC-V: objdump writes addi sp,sp,-16 as "add sp,sp,-16"
        return -value if value < 0 else 0
    if (_ARM_SUB_SP.match(mnemonic) or mnemonic == "add") and ops.startswith("sp,sp,") and "#" not in ops:
        return None  # sp changed by a register: an amount known only at run time (alloca, a VLA)
    return 0


@dataclass(frozen=True)
class FunctionStack:
    """One function of a linked program: the sum of its stack allocations [bytes] (an upper
    bound of its frame: every allocation counted once, whatever the path), the functions it
    calls or jumps to, and whether it calls through a register or allocates a run-time
    amount (then its depth is not bounded by this analysis)."""

    frame: int
    callees: tuple[str, ...]
    unbounded: bool


def program_functions(tc: Toolchain, program: Path) -> dict[str, FunctionStack]:
    """Every function of ``program`` (``objdump -d``) with its :class:`FunctionStack`."""
    out = run([tc.objdump, "-d", "--no-show-raw-insn", program])
    functions: dict[str, FunctionStack] = {}
    name: str | None = None
    frame, callees, unbounded, terminal = 0, [], False, False

    def close(following: str) -> None:
        if name is not None:
            # code without any return or jump runs on into the next function (e.g.
            # __aeabi_dsub into __adddf3): that one counts as a callee. (Whether the last
            # instruction returns cannot be read reliably: literal pools disassemble as
            # instructions.)
            tail = [] if terminal else [following]
            functions[name] = FunctionStack(frame, tuple(dict.fromkeys([*callees, *tail])), unbounded)

    for line in out.splitlines():
        if m := _FUNCTION.match(line.strip()):
            close(m.group(1))
            name, frame, callees, unbounded, terminal = m.group(1), 0, [], False, False
            continue
        m = _INSN.match(line)
        if name is None or m is None:
            continue
        mnemonic, operands = m.group(1), m.group(2).split(";")[0].split("@")[0].strip()
        terminal = terminal or is_terminal(mnemonic, operands)
        allocated = stack_allocation(mnemonic, operands)
        if allocated is None:
            unbounded = True
        else:
            frame += allocated
        if mnemonic in _CALLS or _BRANCH.match(mnemonic):  # a call, or a (conditional) tail call
            target = _TARGET.search(operands)
            if target is not None and target.group(1).startswith(RISCV_SAVE_PREFIX):
                frame += RISCV_SAVE_MAX_BYTES  # part of this frame until the matching restore
            elif target is not None and target.group(1) != name:
                # another function, at its start or inside it (code shared by entry points,
                # e.g. __aeabi_dsub entering __adddf3): its whole depth counts
                callees.append(target.group(1))
        elif mnemonic in ("blx", "jalr"):  # a call through a register: its callee is not known here
            unbounded = True
    close("")
    return functions


def is_terminal(mnemonic: str, operands: str) -> bool:
    """Whether an instruction leaves the function for good: a return, an unconditional jump,
    a trap, or a call (counted so that a function ending in a call to one that does not
    return, e.g. ``exit``, is not taken to run on into the next)."""
    if mnemonic in ("bx", "b", "b.w", "b.n", "j", "jr", "ret", "tail", "mret", "udf", "udf.w", "bkpt", "ebreak"):
        return True
    if mnemonic in ("bl", "blx", "jal", "jalr", "call"):
        return True
    if mnemonic.split(".")[0] in ("pop", "ldmia", "ldm") and "pc" in operands:
        return True
    return mnemonic.startswith("ldr") and operands.replace(" ", "").startswith("pc,")


def function_addresses(tc: Toolchain, program: Path) -> dict[str, int]:
    """Address of every code symbol of ``program`` (``nm``: types T, t, W, w; Thumb
    addresses without their low bit)."""
    out = run([tc.nm, "--defined-only", program])
    addresses = {}
    for line in out.splitlines():
        parts = line.split()
        if len(parts) == 3 and parts[1] in ("T", "t", "W", "w"):
            addresses[parts[2]] = int(parts[0], 16) & ~1
    return addresses


def program_stack_depths(tc: Toolchain, program: Path, names: Sequence[str]) -> dict[str, int]:
    """The deepest stack [bytes] of each function in ``names`` and everything it calls, from
    the disassembly of the linked ``program`` (:func:`program_functions`). Raises
    :class:`ToolchainError` for a function that is missing, recursive or unbounded."""
    functions = program_functions(tc, program)
    # objdump names a function by one of the symbols at its address (cosf may be listed as
    # an alias of it, __aeabi_dadd as __adddf3): every symbol at the address names it
    by_address = {address: name for name, address in function_addresses(tc, program).items() if name in functions}
    for name, address in function_addresses(tc, program).items():
        if name not in functions and address in by_address:
            functions[name] = functions[by_address[address]]
    memo: dict[str, int] = {}

    def depth(fn: str, seen: frozenset[str]) -> int:
        if fn in memo:
            return memo[fn]
        info = functions.get(fn)
        if info is None:
            raise ToolchainError(f"{fn} is not in {program.name}: its stack depth is unknown")
        if info.unbounded:
            raise ToolchainError(f"{fn} in {program.name} allocates stack at run time or calls through a pointer")
        below = 0
        for callee in (c for c in info.callees if c):
            if callee in seen:
                raise ToolchainError(f"recursion through {callee} in {program.name}: stack depth is unbounded")
            below = max(below, depth(callee, seen | {callee}))
        memo[fn] = info.frame + below
        return memo[fn]

    return {fn: depth(fn, frozenset({fn})) for fn in names}
