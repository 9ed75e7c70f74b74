"""Issue 11, "Defects to fix" 2, 3, 4, 7, 8 and 9: no input a user can type produces a traceback.

Every user error is one line ``annsym: error: ...`` naming the option, key or file (exit status
2); a diverging run on any backend writes the rows it has, says where it stopped and exits 1;
outputs hold one run's complete set; help texts and the README say what the tools do.
"""

from __future__ import annotations

import json
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from annsym.cli import main
from codegen.outdir import MARKER
from sim.outputs import read_csv

ROOT = Path(__file__).resolve().parents[2]

needs_qemu = pytest.mark.needs_tool("qemu-system-arm")
needs_arm = pytest.mark.needs_tool("arm-none-eabi-gcc")
needs_gcc = pytest.mark.needs_tool("gcc")

#: gains that make the sampled loop diverge within the first samples
DIVERGING = "K2 = [1e5, 1e5, 1e5]\n"


def one_error_line(capsys: pytest.CaptureFixture[str], *words: str) -> str:
    """The single stderr line of a refused command; it names ``words``."""
    err = [ln for ln in capsys.readouterr().err.splitlines() if ln.strip()]
    assert len(err) == 1, err
    assert err[0].startswith("annsym: error: ") and "Traceback" not in err[0]
    for word in words:
        assert word in err[0], (word, err[0])
    return err[0]


def config(tmp_path: Path, text: str | bytes, name: str = "c.toml") -> Path:
    path = tmp_path / name
    if isinstance(text, bytes):
        path.write_bytes(text)
    else:
        path.write_text(text)
    return path


# --- defect 2 and 3: TOML values of the wrong kind name the key and the file ----------------


@pytest.mark.parametrize(
    "text, key",
    [
        ("[K1]\na = 1\n", "K1"),  # defect 2: a table (was TypeError)
        ("K1 = 1979-05-27\n", "K1"),  # defect 2: a date (was TypeError)
        ('K1 = "five"\n', "K1"),  # defect 3: "could not convert string to float"
        (b"K1 = 5.0\n\xff\xfe = 1\n", "UTF-8"),  # defect 3: no file name
    ],
)
def test_bad_toml_value_names_key_and_file(tmp_path, capsys, text, key):
    """Defects 2 and 3: a config value of the wrong kind (or bytes that are not UTF-8) is one
    line naming the key (or the encoding) and the file."""
    path = config(tmp_path, text)
    assert main(["simulate", "--config", str(path), "--out", str(tmp_path / "out")]) == 2
    one_error_line(capsys, key, str(path))
    assert not (tmp_path / "out").exists()


# --- defect 4: silently ignored input is refused --------------------------------------------


@pytest.mark.parametrize(
    "text, words",
    [
        ("Kk1 = 99\n[controller]\nK1 = 5.0\n", ["Kk1", "[controller]"]),
        ("K2 = -1\n[controller]\nK1 = 5.0\n", ["K2", "[controller]"]),
        ("[controller]\nK1 = 5.0\n[simulation]\nduration = 3\n", ["simulation", "[controller]"]),
        ("[simulation]\nduration = 3\n", ["[simulation]", "unknown table"]),
    ],
)
def test_config_keys_beside_controller_table_are_refused(tmp_path, capsys, text, words):
    """Defect 4: top-level keys beside a ``[controller]`` table and a ``[simulation]`` table
    were ignored (exit 0); now one line names them and the file."""
    path = config(tmp_path, text)
    assert main(["simulate", "--config", str(path), "--out", str(tmp_path / "out")]) == 2
    one_error_line(capsys, str(path), *words)


@pytest.mark.parametrize(
    "argv, words",
    [
        (["--mode", "continuous", "--rate", "1000"], ["--rate", "--mode sampled"]),
        (["--seed", "5"], ["--seed", "--init random"]),
        (["--backend", "python", "--precision", "float"], ["--precision", "--backend c"]),
        (["--mode", "sampled", "--backend", "qemu", "--precision", "double"], ["--precision double", "float"]),
        (["--mode", "sampled", "--backend", "c", "--target", "cortex-m7"], ["--target", "--backend qemu"]),
        (
            ["--mode", "sampled", "--backend", "qemu", "--target", "riscv32", "--precision", "double"],
            ["--precision double", "riscv32", "cortex-m7"],
        ),
    ],
)
def test_ignored_options_are_refused(tmp_path, capsys, argv, words):
    """Defect 4: options the chosen mode or backend would ignore are one line, exit 2."""
    assert main(["simulate", *argv, "--out", str(tmp_path / "out")]) == 2
    one_error_line(capsys, *words)
    assert not (tmp_path / "out").exists()


# --- defect 3: messages name the option, the variable, the path -----------------------------


@pytest.mark.parametrize("command", ["generate", "build", "simulate"])
def test_out_file_is_not_a_directory(tmp_path, capsys, command):
    """Defect 3: ``--out FILE`` says "not a directory" (was [Errno 20] / [Errno 17] / File exists)."""
    path = tmp_path / "file"
    path.write_text("mine\n")
    assert main([command, "--out", str(path)]) == 2
    one_error_line(capsys, "--out", str(path), "not a directory")
    assert path.read_text() == "mine\n"


@needs_gcc
@pytest.mark.parametrize("backend", ["c", pytest.param("qemu", marks=[needs_arm, needs_qemu])])
def test_unusable_cache_names_variable_and_path(tmp_path, capsys, monkeypatch, backend):
    """Defect 3: ``ANNSYM_CACHE=/proc/x`` names the variable and the path (was a bare [Errno 2])."""
    monkeypatch.setenv("ANNSYM_CACHE", "/proc/annsym-x")
    argv = ["simulate", "--mode", "sampled", "--backend", backend, "--duration", "0.01", "--out", str(tmp_path / "o")]
    assert main(argv) == 2
    one_error_line(capsys, "ANNSYM_CACHE", "/proc/annsym-x")


@pytest.mark.parametrize(
    "argv, option",
    [
        (["simulate", "--duration", "-1"], "--duration"),
        (["simulate", "--mode", "sampled", "--rate", "0"], "--rate"),
        (["simulate", "--n-hidden", "0"], "--n-hidden"),
        (["simulate", "--init", "random", "--seed", "-3"], "--seed"),
        (["run", "--duration", "-1"], "--duration"),
        (["run", "--qemu-seconds", "nan"], "--qemu-seconds"),
    ],
)
def test_bad_numbers_name_the_option(tmp_path, capsys, argv, option):
    """Defect 3: a number out of range is one line naming the option as the user typed it."""
    assert main([*argv, "--out", str(tmp_path / "out")]) == 2
    one_error_line(capsys, option)
    assert not (tmp_path / "out").exists()


def test_verify_negative_seed_names_the_option(capsys):
    """Defect 3: ``verify --seed -1`` names ``--seed`` (was "expected non-negative integer")."""
    assert main(["verify", "--seed", "-1"]) == 2
    one_error_line(capsys, "--seed")


def test_soak_negative_minutes_names_the_option():
    """Defect 3: ``python -m codegen.soak --minutes -1`` names ``--minutes`` (was "seconds … -60")."""
    proc = subprocess.run(
        [sys.executable, "-m", "codegen.soak", "--minutes", "-1"], cwd=ROOT, capture_output=True, text=True
    )
    assert proc.returncode == 2
    err = proc.stderr.strip().splitlines()
    assert len(err) == 1 and "--minutes" in err[0] and "Traceback" not in proc.stderr


@pytest.mark.parametrize("argv, option", [(["--rates", "0"], "--rates"), (["--duration", "-1"], "--duration")])
def test_rate_study_bad_options_are_one_line(argv, option):
    """Defects 2 and 8: ``python -m sim.rate_study --rates 0`` / ``--duration -1`` raised
    SimulationError; now one line naming the option, exit 2."""
    proc = subprocess.run(
        [sys.executable, "-m", "sim.rate_study", *argv], cwd=ROOT, capture_output=True, text=True, timeout=120
    )
    assert proc.returncode == 2
    err = proc.stderr.strip().splitlines()
    assert len(err) == 1 and option in err[0] and "Traceback" not in proc.stderr


def test_debug_still_shows_the_traceback(tmp_path):
    """``--debug`` keeps the traceback of a user error."""
    path = tmp_path / "file"
    path.write_text("")
    proc = subprocess.run(
        [sys.executable, "-m", "annsym.cli", "--debug", "simulate", "--out", str(path)],
        cwd=ROOT,
        capture_output=True,
        text=True,
    )
    assert proc.returncode != 0 and "Traceback" in proc.stderr


# --- defect 2: a diverging run on any backend writes its rows and exits 1 --------------------


def _diverging_run(tmp_path, capsys, backend):
    cfg = config(tmp_path, DIVERGING)
    out = tmp_path / "out"
    argv = ["simulate", "--mode", "sampled", "--backend", backend, "--duration", "1", "--config", str(cfg)]
    assert main([*argv, "--out", str(out), "--no-figures"]) == 1
    err = capsys.readouterr().err
    assert "Traceback" not in err and "t = " in err
    columns, rows = read_csv(out / "trajectory.csv")
    assert columns[0] == "t" and len(rows) >= 1 and np.all(np.isfinite(rows))
    summary = json.loads((out / "summary.json").read_text())
    assert summary["diverged"]
    return err, rows


def test_diverging_python_run_writes_rows_and_exits_1(tmp_path, capsys):
    """Defect 2 (reference behaviour): the Python backend writes the partial rows and exits 1."""
    _diverging_run(tmp_path, capsys, "python")


@needs_gcc
def test_diverging_c_run_writes_rows_and_exits_1(tmp_path, capsys):
    """Defect 2: the C example stops with exit status 3 on a controller error; the backend
    writes the rows before, prints the error code's message and the time, and exits 1
    (was ClosedLoopCError's traceback)."""
    err, _ = _diverging_run(tmp_path, capsys, "c")
    assert "annsym_step at t = " in err and "not finite" in err


@needs_qemu
@needs_arm
def test_diverging_qemu_run_writes_rows_and_exits_1(tmp_path, capsys):
    """Defect 2: the firmware's error record is reported with the signed code (−9, not
    18446744073709551607) and its message, and the rows before it are parsed, not raw hex."""
    err, _ = _diverging_run(tmp_path, capsys, "qemu")
    assert "status -9" in err and "18446744073709551607" not in err


def test_firmware_error_record_is_signed_and_keeps_rows():
    """Defect 2: ``X 18446744073709551607 msg`` is status −9 with the rows logged before."""
    from codegen import qemu

    columns = ["t", "a"]
    one, two = (f"{int(np.float32(v).view(np.uint32)):08x}" for v in (0.0, 2.5))
    text = f"annsym-closed-loop 1 4 2\nR {one} {two}\nX 18446744073709551607 an input is not finite\n"
    with pytest.raises(qemu.FirmwareStoppedError) as info:
        qemu.parse_output(text, columns)
    assert info.value.code == -9 and info.value.message == "an input is not finite"
    assert info.value.rows.tolist() == [[0.0, 2.5]]
    assert "status -9" in str(info.value) and "t = 0" in str(info.value)


@needs_gcc
def test_c_backend_with_other_hidden_layer_size(tmp_path, capsys):
    """Defect 2: ``--backend c`` with ``N_h = 10`` in the config runs (was ClosedLoopCError,
    "params.txt:5: gamma_w needs 61 numbers")."""
    cfg = config(tmp_path, "N_h = 10\n")
    argv = ["simulate", "--mode", "sampled", "--backend", "c", "--duration", "0.05", "--config", str(cfg)]
    assert main([*argv, "--out", str(tmp_path / "out"), "--no-figures", "--quiet"]) == 0
    _, rows = read_csv(tmp_path / "out" / "trajectory.csv")
    assert len(rows) == 51


@needs_gcc
def test_diverging_main_job_writes_partial_outputs_and_exits_1(tmp_path, capsys):
    """Defect 2: ``annsym run`` with diverging gains stops at the first diverging step, writes
    that step's rows into its folder and exits 1 (was a SimulationDivergedError traceback)."""
    cfg = config(tmp_path, DIVERGING)
    out = tmp_path / "out"
    assert main(["run", "--duration", "1", "--qemu-seconds", "0", "--config", str(cfg), "--out", str(out)]) == 1
    err = capsys.readouterr().err
    assert "diverged at t = " in err and "Traceback" not in err
    _, rows = read_csv(out / "python-continuous" / "trajectory.csv")
    assert len(rows) >= 1 and (out / "generated_c" / "manifest.json").is_file()


# --- defect 7: a folder always holds one run's complete, consistent set ----------------------


def test_failing_run_leaves_no_out_folder(tmp_path, capsys):
    """Defect 7: a run refused or failing before it writes leaves no empty ``--out``."""
    out = tmp_path / "new" / "out"
    assert main(["simulate", "--duration", "-1", "--out", str(out)]) == 2
    assert not out.exists()
    cfg = config(tmp_path, "K1 = 'x'\n")
    assert main(["simulate", "--config", str(cfg), "--out", str(out)]) == 2
    assert not out.exists()
    assert not [p for p in tmp_path.rglob("*") if p.name.endswith(".partial")]


def test_diverged_run_replaces_earlier_figures(tmp_path, capsys):
    """Defect 7: a diverged run into an existing ``--out`` does not leave the previous run's
    figures beside its CSV."""
    out = tmp_path / "out"
    assert main(["simulate", "--mode", "sampled", "--duration", "0.05", "--out", str(out), "--quiet"]) == 0
    assert (out / "fig4_torques.png").is_file()
    cfg = config(tmp_path, DIVERGING)
    argv = ["simulate", "--mode", "sampled", "--duration", "1", "--config", str(cfg), "--out", str(out)]
    assert main([*argv, "--quiet"]) == 1
    assert sorted(p.name for p in out.iterdir()) == [MARKER, "summary.json", "trajectory.csv"]
    assert json.loads((out / "summary.json").read_text())["diverged"]


def test_out_folder_of_other_files_is_refused(tmp_path, capsys):
    """Defect 7: a folder annsym did not write (a mistyped ``--out``) is refused, never
    replaced."""
    out = tmp_path / "mine"
    out.mkdir()
    (out / "notes.txt").write_text("keep\n")
    assert main(["simulate", "--duration", "0.05", "--out", str(out)]) == 2
    one_error_line(capsys, "--out", "notes.txt")
    assert (out / "notes.txt").read_text() == "keep\n"


def test_generate_out_leaves_no_stale_files(tmp_path, capsys):
    """Defect 7, with issue 17's rule: ``generate --out`` into an earlier generated folder
    leaves exactly the new generation of its own files (the earlier one's files it no longer
    writes are removed), and never removes a file it did not write; a non-empty folder that
    annsym did not write is refused."""
    out = tmp_path / "gen"
    argv = ["generate", "--precision", "float", "--out", str(out)]
    assert main(argv) == 0
    assert (out / "speed_float" / "annsym.c").is_file()
    assert main([*argv, "--variant", "size"]) == 0
    first = sorted(p.relative_to(out) for p in out.rglob("*"))
    assert not (out / "speed_float").exists()
    (out / "size_float" / "old_file.c").write_text("/* the user's */\n")
    (out / "stale_dir").mkdir()
    assert main([*argv, "--variant", "size"]) == 0
    assert sorted(p.relative_to(out) for p in out.rglob("*")) == sorted(
        [*first, Path("size_float/old_file.c"), Path("stale_dir")]
    )
    assert "size_float/old_file.c" in capsys.readouterr().err
    manifest = json.loads((out / "manifest.json").read_text())
    assert set(manifest["files"]) <= {str(p) for p in first}
    other = tmp_path / "other"
    other.mkdir()
    (other / "notes.txt").write_text("keep\n")
    capsys.readouterr()
    assert main(["generate", "--out", str(other)]) == 2
    one_error_line(capsys, "--out", "notes.txt")


# --- defect 8: help texts -------------------------------------------------------------------


def _help(*argv: str) -> str:
    proc = subprocess.run(
        [sys.executable, "-m", *argv, "--help"], cwd=ROOT, capture_output=True, text=True, timeout=120
    )
    assert proc.returncode == 0, proc.stderr
    return re.sub(r"\s+", " ", proc.stdout)


def test_help_texts_are_complete():
    """Defect 8: ``--trajectory``, ``simulate --out``, ``run --out/--duration`` and the rate
    study's options have help; the default ``--seed`` is stated; ``build --help`` does not
    claim the Cortex-M4 speed build is -O2 (it is -Os; the host's speed build is -O2)."""
    simulate = _help("annsym.cli", "simulate")
    assert re.search(r"--trajectory NAME\|FILE.csv \w", simulate)
    assert re.search(r"--out DIR output folder", simulate)
    assert re.search(r"--seed N .*default 0", simulate)
    run = _help("annsym.cli", "run")
    assert re.search(r"--out DIR output folder", run) and re.search(r"--duration S simulated time", run)
    build = _help("annsym.cli", "build")
    assert "Cortex-M4: speed -Os" in build and "host: speed -O2" in build
    study = _help("sim.rate_study")
    assert re.search(r"--rates HZ \[HZ \.\.\.\] controller rates", study)
    assert re.search(r"--duration S simulated time", study)


# --- defect 9: docs -------------------------------------------------------------------------


def test_soak_table_has_as_many_header_cells_as_data_cells():
    """Defect 9: the soak's Markdown table had an unescaped ``|`` in a header cell (16 header
    cells for 14 data cells); every row now has the header's cell count."""
    from codegen.soak import COLUMNS, SoakResult, format_table

    rows = np.zeros((2, len(COLUMNS)))
    rows[:, 0] = (1, 2)
    table = format_table(SoakResult(rows, 8000, 4000.0, 1.0, 0, ""), "min").split("\n\n")[0].splitlines()

    def cells(line: str) -> int:
        return len(re.split(r"(?<!\\)\|", line.strip())) - 2

    assert len(table) == 4
    assert {cells(line) for line in table} == {14}


def test_readme_rate_table_has_the_rows_the_tool_prints():
    """Defect 9: the README's rate table lists every rate ``python -m sim.rate_study`` prints."""
    from sim.rate_study import DEFAULT_RATES

    readme = (ROOT / "README.md").read_text()
    section = readme[readme.index("**Sampled against continuous**") :]
    for rate in DEFAULT_RATES:
        assert f"\n| {rate:.0f} Hz |" in section, rate


def test_readme_names_memcpy_and_memset():
    """Defect 9: the README said only ``<math.h>`` is needed; the Cortex-M4 library also needs
    ``memcpy`` and ``memset`` (``<string.h>``)."""
    readme = re.sub(r"\s+", " ", (ROOT / "README.md").read_text())
    sentence = readme[readme.index("No `malloc`") :][:400]
    assert "`memcpy`" in sentence and "`memset`" in sentence and "`<string.h>`" in sentence
