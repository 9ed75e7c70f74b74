"""Every generated .c compiles cleanly under strict flags; the controller objects are
MCU-clean (no heap, no I/O, no writable globals, annsym_ symbols only) and the float builds
do float arithmetic only; the harness runs clean under AddressSanitizer and UBSan."""

from __future__ import annotations

import re
import shutil
import subprocess

import pytest

from codegen.compile import STRICT_FLAGS, build_example, compile_tree
from codegen.generator import DEFAULT_OUT, TREE_BUILDS

BUILDS = [f"{v}_{p}" for v, p in TREE_BUILDS]
PIC_FLAGS = (*STRICT_FLAGS, "-O2", "-fPIC")
SOURCES = sorted(p.relative_to(DEFAULT_OUT) for p in DEFAULT_OUT.rglob("*.c") if "build" not in p.parts)
#: what the controller may call: <math.h> and the memory functions GCC emits for copies
MATH_DOUBLE = {"exp", "tanh", "sqrt", "sin", "cos", "sincos", "tan", "log", "pow", "fmax", "fmin", "fabs", "atan2"}
MATH_FLOAT = {name + "f" for name in MATH_DOUBLE}
MEMORY = {"memcpy", "memset", "memmove"}
FORBIDDEN = re.compile(
    r"^(malloc|calloc|realloc|free|_?printf|fprintf|puts|putchar|fopen|fwrite|fputs|stdout|stderr|abort|exit)$"
)
#: SSE2 double-precision arithmetic and conversions (x86-64): none may appear in a float object
DOUBLE_OPS = re.compile(
    r"\s(addsd|subsd|mulsd|divsd|sqrtsd|maxsd|minsd|comisd|ucomisd|cvtss2sd|cvtsd2ss|cvtsi2sd\w*|cvttsd2si\w*)\s"
)


def nm(obj, *flags) -> list[tuple[str, str]]:
    out = subprocess.run(["nm", *flags, str(obj)], capture_output=True, text=True, check=True).stdout
    rows = []
    for line in out.splitlines():
        parts = line.split()
        if len(parts) >= 2:
            rows.append((parts[-2], parts[-1]))
    return rows


@pytest.fixture(scope="module")
def objects(tmp_path_factory):
    """Every generated .c compiled with -std=c99 -pedantic -Wall -Wextra -Werror -O2 -fPIC
    (float builds also -Wdouble-promotion -Wfloat-conversion); relative path -> object.
    The objects are cached for the session (test_codegen_external links the same ones)."""
    if shutil.which("gcc") is None:
        pytest.skip("gcc not found; install with: apt-get install -y gcc")
    return compile_tree(DEFAULT_OUT, tmp_path_factory.getbasetemp() / "codegen-objects", PIC_FLAGS)


@pytest.fixture(scope="module")
def sanitizer_dir(tmp_path_factory):
    return tmp_path_factory.mktemp("sanitizers")


@pytest.mark.needs_tool("gcc")
def test_every_source_compiles_strict(objects):
    """gcc -std=c99 -pedantic -Wall -Wextra -Werror accepts every generated .c (CasADi's own
    files silence their unused-parameter warnings in their banner only)."""
    assert set(objects) == set(SOURCES)
    assert len(SOURCES) == 4 * len(BUILDS) // 2 + 4


@pytest.mark.needs_tool("clang")
@pytest.mark.parametrize("build", BUILDS)
def test_controller_compiles_with_clang(build, tmp_path):
    """The controller builds are portable C99: clang with the same strict flags."""
    for name in ("annsym.c", "annsym_controller_casadi.c"):
        src = DEFAULT_OUT / build / name
        cmd = ["clang", *STRICT_FLAGS, "-O2", f"-I{src.parent}", "-c", str(src), "-o", str(tmp_path / f"{name}.o")]
        proc = subprocess.run(cmd, capture_output=True, text=True, check=False)
        assert proc.returncode == 0, proc.stderr


@pytest.mark.needs_tool("gcc")
@pytest.mark.parametrize("build", BUILDS)
def test_controller_objects_are_mcu_clean(objects, build):
    """nm of the controller objects: no malloc/free/printf/stdio, only <math.h> (and the
    memory functions a struct copy may become); every defined global starts with annsym_;
    no writable data or bss (two controllers in one program cannot interfere)."""
    for name in ("annsym.c", "annsym_controller_casadi.c"):
        obj = objects[DEFAULT_OUT.joinpath(build, name).relative_to(DEFAULT_OUT)]
        undefined = {sym for kind, sym in nm(obj, "-u") if kind == "U"}
        assert not {s for s in undefined if FORBIDDEN.match(s)}, undefined
        stages = {s for s in undefined if s.startswith("annsym_ctl_")}  # defined by the other object
        assert undefined - stages <= MATH_DOUBLE | MATH_FLOAT | MEMORY, undefined - stages
        defined = nm(obj, "--defined-only")
        globals_ = [sym for kind, sym in defined if kind.isupper()]
        assert globals_ and all(sym.startswith("annsym_") for sym in globals_), globals_
        writable = [(kind, sym) for kind, sym in defined if kind in "DdBbCGgSs"]
        assert writable == [], writable


@pytest.mark.needs_tool("gcc")
@pytest.mark.parametrize("build", [b for b in BUILDS if b.endswith("_float")])
def test_float_build_has_no_double_operations(objects, build):
    """Single precision for real: the float objects call expf/tanhf/sqrtf…, never the
    double functions, and contain no double-precision SSE arithmetic or conversion."""
    for name in ("annsym.c", "annsym_controller_casadi.c"):
        obj = objects[DEFAULT_OUT.joinpath(build, name).relative_to(DEFAULT_OUT)]
        undefined = {sym for kind, sym in nm(obj, "-u") if kind == "U"}
        assert not (undefined & MATH_DOUBLE), undefined & MATH_DOUBLE
        asm = subprocess.run(["objdump", "-d", str(obj)], capture_output=True, text=True, check=True).stdout
        assert not DOUBLE_OPS.findall(asm), sorted(set(DOUBLE_OPS.findall(asm)))
    called = set()
    for name in ("annsym.c", "annsym_controller_casadi.c"):
        called |= {sym for kind, sym in nm(objects[DEFAULT_OUT.joinpath(build, name).relative_to(DEFAULT_OUT)], "-u")}
    assert {"expf", "tanhf"} <= called


@pytest.mark.needs_tool("gcc")
@pytest.mark.parametrize("build", ["speed_double", "speed_float", "size_double"])
def test_example_runs_clean_under_sanitizers(build, sanitizer_dir):
    """The closed-loop example built with -fsanitize=address,undefined runs 0.2 s of the
    paper's scenario without a report (any report aborts: -fno-sanitize-recover)."""
    san = ["-fsanitize=address,undefined", "-fno-sanitize-recover=all", "-fno-omit-frame-pointer"]
    exe = build_example(DEFAULT_OUT, build, sanitizer_dir, [*STRICT_FLAGS, "-O1", "-g", *san], ["-O1", *san])
    proc = subprocess.run([str(exe), "--duration", "0.2"], capture_output=True, text=True, check=False)
    assert proc.returncode == 0, proc.stderr[-4000:]
    assert "runtime error" not in proc.stderr and "AddressSanitizer" not in proc.stderr
    assert len(proc.stdout.splitlines()) == 1 + 201


@pytest.mark.needs_tool("gcc")
def test_makefile_builds_the_example(tmp_path):
    """generated_c/Makefile builds an example (strict flags) that runs the scenario."""
    if shutil.which("make") is None:
        pytest.skip("make not found; install with: apt-get install -y make")
    out = tmp_path / "build"
    flags = "CFLAGS=" + " ".join([*STRICT_FLAGS, "-O1"])
    proc = subprocess.run(
        ["make", "-C", str(DEFAULT_OUT), f"OUT={out}", flags, "CC=gcc", str(out / "annsym_example_size_double")],
        capture_output=True,
        text=True,
        check=False,
    )
    assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-2000:]
    run = subprocess.run(
        [str(out / "annsym_example_size_double"), "--duration", "0.01"], capture_output=True, text=True
    )
    assert run.returncode == 0 and len(run.stdout.splitlines()) == 12


@pytest.mark.needs_tool("gcc")
def test_cmake_builds_the_example(tmp_path):
    """generated_c/CMakeLists.txt configures and builds an example."""
    if shutil.which("cmake") is None:
        pytest.skip("cmake not found; install with: apt-get install -y cmake")
    build = tmp_path / "cmake"
    steps = [
        ["cmake", "-S", str(DEFAULT_OUT), "-B", str(build), "-DCMAKE_C_COMPILER=gcc", "-DCMAKE_C_FLAGS=-Werror"],
        ["cmake", "--build", str(build), "--target", "annsym_example_size_double", "-j", "2"],
    ]
    for cmd in steps:
        proc = subprocess.run(cmd, capture_output=True, text=True, check=False)
        assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-2000:]
    run = subprocess.run(
        [str(build / "annsym_example_size_double"), "--duration", "0.01"], capture_output=True, text=True
    )
    assert run.returncode == 0 and len(run.stdout.splitlines()) == 12
