"""The generator: generated_c/ is reproducible byte for byte, banners, manifest, float rewrite."""

from __future__ import annotations

import hashlib
import json

import casadi as ca
import numpy as np
import pytest

from codegen.cli import differences
from codegen.float32 import Float32Error, float_literal, to_single_precision
from codegen.generator import BUILD_FILES, DEFAULT_OUT, TREE_BUILDS, generate, generate_tree
from codegen.outdir import MARKER


@pytest.fixture(scope="module")
def fresh_tree(tmp_path_factory):
    out = tmp_path_factory.mktemp("generated_c")
    manifest = generate_tree(out)
    return out, manifest


def test_regenerate_matches_committed(fresh_tree):
    """`annsym generate` with no options reproduces the committed generated_c/ exactly
    (every build, host/, build files, README, manifest); a difference means generated_c/
    drifted from annsym/ or the generator: run `annsym generate`. (CasADi's output depends
    on its version: the tree records the one it was generated with.)"""
    committed = json.loads((DEFAULT_OUT / "manifest.json").read_text())["generator"]["casadi"]
    if committed != ca.__version__:
        pytest.skip(f"generated_c/ was generated with CasADi {committed}, this is {ca.__version__}")
    out, _ = fresh_tree
    assert differences(out, DEFAULT_OUT) == []


def test_two_runs_identical(fresh_tree, tmp_path):
    """Generation is deterministic: a second run writes the same bytes."""
    out, manifest = fresh_tree
    again = generate_tree(tmp_path / "again")
    assert differences(out, tmp_path / "again") == []
    assert again["content_hash"] == manifest["content_hash"]


def test_banner_on_every_file():
    """Every generated file starts with the "generated — do not edit" banner naming the
    command that regenerates it."""
    files = [p for p in DEFAULT_OUT.rglob("*") if p.is_file() and "build" not in p.relative_to(DEFAULT_OUT).parts]
    assert len(files) > 20
    for path in files:
        text = path.read_text()
        if path.name in ("manifest.json", MARKER):
            first = json.loads(text)["_banner"]
        else:
            first = text.splitlines()[0]
        assert "generated — do not edit" in first, path
        assert "annsym generate" in first, path


def test_manifest_records_versions_options_hash():
    """manifest.json: sorted keys, the CasADi version and options, and a sha256 of each
    file that matches the tree (its content hash over all of them)."""
    text = (DEFAULT_OUT / "manifest.json").read_text()
    manifest = json.loads(text)
    assert text == json.dumps(manifest, indent=2, sort_keys=True, ensure_ascii=False) + "\n"
    assert manifest["generator"]["casadi"] == ca.__version__
    assert manifest["generator"]["casadi_base_options"]["casadi_int"] == "int"
    assert [(b["variant"], b["precision"]) for b in manifest["builds"]] == list(TREE_BUILDS)
    for rel, digest in manifest["files"].items():
        assert hashlib.sha256((DEFAULT_OUT / rel).read_bytes()).hexdigest() == digest, rel
    total = hashlib.sha256("".join(f"{h}  {p}\n" for p, h in sorted(manifest["files"].items())).encode()).hexdigest()
    assert manifest["content_hash"] == total


def test_generate_one_build(tmp_path):
    """The API for other tools: one self-contained build per (precision, variant)."""
    manifest = generate(tmp_path, precision="float", variant="size")
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted([*BUILD_FILES, "manifest.json", MARKER])
    assert manifest["build"]["real"] == "float"
    assert "typedef float annsym_real;" in (tmp_path / "annsym.h").read_text()
    with pytest.raises(ValueError, match="variant"):
        generate(tmp_path / "x", precision="double", variant="fast")
    with pytest.raises(ValueError, match="precision"):
        generate(tmp_path / "y", precision="half", variant="speed")


@pytest.mark.parametrize(
    "text", ["1.0000000000000001e-01", "3.", "1.4285714285714285e-01", "2.7850000000000000e-01", "1e-30", "6.02e23"]
)
def test_float_literal_is_the_rounded_double(text):
    """A float literal reads back as the double constant rounded once to float."""
    out = float_literal(text)
    assert out.endswith("f") and ("." in out or "e" in out)
    assert np.float32(float(out[:-1])) == np.float32(float(text))


def test_single_precision_rewrite():
    """Literals get the suffix f, <math.h> calls their float versions; identifiers,
    integers, comments and strings are left alone; a stray `double` is an error."""
    code = '/* exp(1.5) */ a1=exp(a0)*1.5e-01+sqrt(x2); b=fmax(a1, 2.); casadi_fmax(c, 3); s="sin(0.5)"; i=10;'
    out = to_single_precision(code)
    assert out == (
        '/* exp(1.5) */ a1=expf(a0)*0.15f+sqrtf(x2); b=fmaxf(a1, 2.0f); casadi_fmax(c, 3); s="sin(0.5)"; i=10;'
    )
    with pytest.raises(Float32Error):
        to_single_precision("double x = 1.0;")
    with pytest.raises(Float32Error):
        to_single_precision("a = 1e300;")


def test_cli_check_and_subsets(capsys):
    """`annsym generate --check` passes on the committed tree; --precision/--variant pick
    builds and are named in the banner command."""
    import argparse

    from codegen.cli import add_arguments, command_line, run, selected_builds

    parser = argparse.ArgumentParser()
    add_arguments(parser)
    assert run(parser.parse_args(["--check"])) == 0
    assert "up to date" in capsys.readouterr().out
    assert selected_builds("float", None) == [("speed", "float"), ("size", "float")]
    assert selected_builds(None, "size") == [("size", "double"), ("size", "float")]
    assert command_line("float", "speed") == "annsym generate --precision float --variant speed"
    assert command_line(None, None) == "annsym generate"


def test_direct_io_rewrite():
    """codegen.direct_io: inputs read where used (the temporary is gone), outputs stored
    without the NULL test, a reassigned temporary no longer forwards, unused declarations
    dropped; a body it does not understand is an error, not half rewritten."""
    from codegen.direct_io import DirectIOError, direct_io

    head = (
        "static int casadi_f0(const casadi_real** arg, casadi_real** res, casadi_int* iw, casadi_real* w, int mem) {\n"
    )
    body = (
        "  casadi_real a0, a1, a2;\n"
        "  a0=arg[0]? arg[0][1] : 0;\n"
        "  a1=arg[2]? arg[2][0] : 0;\n"
        "  a2=(a0*a1);\n"
        "  a0=exp(a0);\n"
        "  a2=(a2+a0);\n"
        "  if (res[0]!=0) res[0][0]=a2;\n"
        "  if (res[1]!=0) res[1][3]=a1;\n"
        "  return 0;"
    )
    out = direct_io(head + body + "\n}\n")
    assert (
        out
        == head
        + (
            "  casadi_real a0, a2;\n"
            "  a2=(arg[0][1]*arg[2][0]);\n"
            "  a0=exp(arg[0][1]);\n"
            "  a2=(a2+a0);\n"
            "  res[0][0]=a2;\n"
            "  res[1][3]=arg[2][0];\n"
            "  return 0;"
        )
        + "\n}\n"
    )
    with pytest.raises(DirectIOError):
        direct_io("int f(void) { return 0; }\n")
    with pytest.raises(DirectIOError):
        direct_io(head + body.replace("  return 0;", "  for (;;) {}\n  return 0;") + "\n}\n")
