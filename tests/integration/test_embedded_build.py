"""The Cortex-M4F cross build of the generated controller (``annsym build``).

Checks that the float library is really single precision (no double-precision run-time
symbol: DESIGN "known traps"), that the firmware is built for the M4F's hard-float ABI,
that the measured RAM agrees with the generator's own accounting, and that the host build
through the CLI produces the same artefacts.
"""

from __future__ import annotations

import json
import subprocess

import pytest

from annsym.cli import main as annsym_main
from codegen.embedded.symbols import double_precision_calls, is_double_precision
from codegen.embedded.toolchain import toolchain, undefined_symbols
from codegen.qemu import firmware

VARIANTS = ("speed", "size")


@pytest.fixture(scope="module", params=VARIANTS)
def m4_float(request, tmp_path_factory):
    """The float Cortex-M4 build of one variant (cached across runs by content hash)."""
    return firmware(tmp_path_factory.mktemp(f"m4-{request.param}"), request.param, "float")


@pytest.mark.needs_tool("arm-none-eabi-gcc")
def test_m4_artefacts(m4_float):
    """``annsym build --target cortex-m4`` writes the library, its headers, the firmware and
    size.json; the firmware uses the hard-float ABI of the single-precision FPU."""
    out = m4_float.out_dir
    for name in ("libannsym.a", "firmware.elf", "size.json", "include/annsym.h"):
        assert (out / name).is_file(), name
    size = json.loads((out / "size.json").read_text())
    assert size["target"] == "cortex-m4" and size["precision"] == "float"
    assert size["flash_bytes"] == size["library"]["text"] + size["library"]["data"] > 0
    assert size["ram_bytes"] == sum(size["ram"].values())
    for path in (out / "libannsym.a", out / "firmware.elf"):
        attrs = subprocess.run(
            ["arm-none-eabi-readelf", "-A", str(path)], capture_output=True, text=True, check=True
        ).stdout
        for tag in ("Tag_CPU_arch: v7E-M", "Tag_FP_arch: VFPv4-D16", "Tag_ABI_VFP_args: VFP registers"):
            assert attrs.count(tag) == attrs.count("File Attributes") > 0, (path.name, tag)


@pytest.mark.needs_tool("arm-none-eabi-gcc")
def test_float_library_is_single_precision(m4_float):
    """A float libannsym.a needs no double-precision helper (``__aeabi_d*``, conversions)
    and no double <math.h> function (exp, tanh, sqrt, sin, cos, fabs, …): ``nm -u``."""
    tc = toolchain("cortex-m4")
    undefined = undefined_symbols(tc, m4_float.library)
    doubles = sorted(s for s in undefined if is_double_precision(s))
    if doubles:
        ci = sorted((m4_float.out_dir / "obj" / "lib").glob("*.ci"))
        calls = double_precision_calls(doubles, ci, [m4_float.out_dir / "src" / "controller"])
        pytest.fail("double precision in the float library:\n" + "\n".join(map(str, calls)))
    # the float versions are what it calls instead, and the objects say so themselves
    assert {"expf", "tanhf"} <= undefined
    attrs = subprocess.run(
        ["arm-none-eabi-readelf", "-A", str(m4_float.library)], capture_output=True, text=True, check=True
    ).stdout
    assert attrs.count("Tag_ABI_HardFP_use: SP only") == attrs.count("File Attributes") > 0


@pytest.mark.needs_tool("arm-none-eabi-gcc")
def test_state_size_matches_generator(m4_float):
    """sizeof(annsym_state) compiled for the M4 equals the generator's manifest figure (the
    caller allocates exactly what the manifest promises)."""
    manifest = json.loads((m4_float.out_dir / "src" / "controller" / "manifest.json").read_text())
    assert m4_float.size["ram"]["state_bytes"] == manifest["build"]["memory"]["state"]


def test_double_symbol_classification():
    """The symbols the float test rejects, and some it must accept."""
    for sym in (
        "__aeabi_dadd",
        "__aeabi_f2d",
        "__aeabi_d2f",
        "__aeabi_i2d",
        "__aeabi_cdcmple",
        "exp",
        "tanh",
        "sqrt",
        "sin",
        "cos",
        "fabs",
        "fmax",
        "__adddf3",
        "__extendsfdf2",
    ):
        assert is_double_precision(sym), sym
    for sym in (
        "expf",
        "tanhf",
        "sqrtf",
        "fmaxf",
        "memcpy",
        "memset",
        "__aeabi_fadd",
        "__aeabi_idiv",
        "__aeabi_uldivmod",
        "__aeabi_f2iz",
    ):
        assert not is_double_precision(sym), sym


@pytest.mark.needs_tool("gcc")
def test_cli_host_build(tmp_path, capsys):
    """``annsym build --target host`` gives the library, headers, size.json and the host
    closed-loop program; the program runs and logs rows."""
    out = tmp_path / "host"
    status = annsym_main(["build", "--target", "host", "--precision", "float", "--variant", "size", "--out", str(out)])
    assert status == 0
    printed = capsys.readouterr().out
    assert "flash" in printed and str(out) in printed
    for name in ("libannsym.a", "closed_loop", "size.json", "include/annsym.h"):
        assert (out / name).is_file(), name
    size = json.loads((out / "size.json").read_text())
    assert size["target"] == "host" and size["variant"] == "size"
    proc = subprocess.run(
        [str(out / "closed_loop"), "3", "2", "1", "39800000", "3f800000"],
        capture_output=True,
        text=True,
        check=True,
        timeout=60,
    )
    assert sum(line.startswith("R ") for line in proc.stdout.splitlines()) == 3
    assert proc.stdout.rstrip().endswith("END")


@pytest.mark.needs_tool("arm-none-eabi-gcc")
def test_double_report_names_the_construct(tmp_path):
    """When double precision does slip in, the report names the symbol, the calling
    function and the source line (from GCC's call graph)."""
    src = tmp_path / "leak.c"
    src.write_text("#include <math.h>\nfloat leak(float x)\n{\n    return (float)exp(x) * 0.1f;\n}\n")
    tc = toolchain("cortex-m4")
    obj = tmp_path / "leak.o"
    subprocess.run([tc.cc, *tc.cflags("size"), "-fcallgraph-info=su", "-c", str(src), "-o", str(obj)], check=True)
    undefined = undefined_symbols(tc, obj)
    assert {"exp", "__aeabi_f2d", "__aeabi_d2f"} <= undefined
    calls = {c.symbol: c for c in double_precision_calls(undefined, [obj.with_suffix(".ci")], [tmp_path])}
    assert calls["exp"].caller == "leak"
    assert calls["exp"].source == "return (float)exp(x) * 0.1f;"
    assert "leak.c:4" in str(calls["exp"])
