"""Issue 17, part 1 (and the staging and study items of part 3; issue 18, item 1): annsym
deletes only what it wrote, and only inside its own folders.

Rows a–h of the issue's table are one test each (named ``test_<row>_...``), plus symbolic
links inside an output folder and inside the cache pointing out of them. Every test runs in a
``tmp_path`` sandbox; command-line runs go through ``python -m annsym.cli`` with this tree on
``PYTHONPATH``, and check that no file outside what the command may write changed (hashes of
every file of the sandbox before and after). The rules are :mod:`codegen.outdir`'s and
:mod:`codegen.cache`'s."""

from __future__ import annotations

import hashlib
import json
import os
import socket
import subprocess
import sys
from pathlib import Path

import pytest

from codegen import cache, outdir
from codegen.outdir import MARKER

ROOT = Path(__file__).resolve().parents[2]
needs_gcc = pytest.mark.needs_tool("gcc")

#: the cheapest runs of each command
SIMULATE = ["simulate", "--robot", "planar2", "--mode", "sampled", "--duration", "0.2", "--no-figures", "--quiet"]
GENERATE = ["generate", "--robot", "planar2"]
BUILD = ["build", "--robot", "planar2", "--target", "host"]


@pytest.fixture(scope="module")
def shared_cache(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """One cache for the runs of this module (a compiled artefact is built once)."""
    return tmp_path_factory.mktemp("cache")


def run_cli(
    *argv: str, cwd: Path, cache_dir: Path | str | None, env: dict[str, str] | None = None
) -> subprocess.CompletedProcess[str]:
    """``python -m annsym.cli ARGV`` in ``cwd`` with this tree's code and ``ANNSYM_CACHE`` set
    to ``cache_dir`` (a string as is: the test of an empty or relative value)."""
    full = {k: v for k, v in os.environ.items() if k not in ("ANNSYM_CACHE", "ANNSYM_CACHE_MAX_MB")}
    full["PYTHONPATH"] = str(ROOT)
    if cache_dir is not None:
        full["ANNSYM_CACHE"] = str(cache_dir)
    full.update(env or {})
    return subprocess.run(
        [sys.executable, "-m", "annsym.cli", *argv], cwd=cwd, env=full, capture_output=True, text=True, timeout=600
    )


def snapshot(root: Path) -> dict[str, str]:
    """Every file and link below ``root`` (links not followed) -> sha256 of its content (a
    link: of its target's name)."""
    out = {}
    for dirpath, dirnames, filenames in os.walk(root):
        for name in [*filenames, *(d for d in dirnames if (Path(dirpath) / d).is_symlink())]:
            p = Path(dirpath) / name
            data = os.readlink(p).encode() if p.is_symlink() else p.read_bytes()
            out[str(p.relative_to(root))] = hashlib.sha256(data).hexdigest()
    return out


def one_error(proc: subprocess.CompletedProcess[str], *words: str) -> str:
    """The refused command's single stderr line (status 2, no traceback), naming ``words``."""
    lines = [ln for ln in proc.stderr.splitlines() if ln.strip()]
    assert proc.returncode == 2, proc.stderr
    assert len(lines) == 1 and lines[0].startswith("annsym: error: "), lines
    for word in words:
        assert word in lines[0], (word, lines[0])
    return lines[0]


def user_files(root: Path, files: dict[str, str]) -> None:
    for rel, text in files.items():
        (root / rel).parent.mkdir(parents=True, exist_ok=True)
        (root / rel).write_text(text)


def tamper(folder: Path, *listed: str) -> None:
    """List ``listed`` in the marker (and the manifest) of ``folder``, as a tampered pull
    request would."""
    marker = json.loads((folder / MARKER).read_text())
    marker["files"] += list(listed)
    (folder / MARKER).write_text(json.dumps(marker))
    manifest = folder / "manifest.json"
    if manifest.is_file():
        data = json.loads(manifest.read_text())
        data["files"].update(dict.fromkeys(listed, "0" * 64))
        manifest.write_text(json.dumps(data))


# --- a: an empty or relative ANNSYM_CACHE ---------------------------------------------------


@pytest.mark.parametrize("value", ["", "  ", "relative/cache", "."])
def test_a_empty_or_relative_cache_is_an_error(tmp_path: Path, value: str) -> None:
    """Row a: ``ANNSYM_CACHE= annsym cache --clear`` deleted the working folder; an empty or
    relative value is now one line naming ANNSYM_CACHE, and nothing is touched."""
    user_files(tmp_path, {"notes.txt": "mine\n", "src/main.c": "int main(void){return 0;}\n", "x.so": "so\n"})
    before = snapshot(tmp_path)
    for argv in (["cache", "--clear"], ["cache", "--info"]):
        one_error(run_cli(*argv, cwd=tmp_path, cache_dir=value), "ANNSYM_CACHE")
    assert snapshot(tmp_path) == before


def test_a_cache_root_api() -> None:
    """Row a, the API: :func:`codegen.cache.cache_root` refuses an empty or relative value."""
    with pytest.MonkeyPatch.context() as mp:
        for value in ("", "rel", "./x"):
            mp.setenv("ANNSYM_CACHE", value)
            with pytest.raises(cache.CacheError, match="ANNSYM_CACHE"):
                cache.cache_root()
        mp.setenv("ANNSYM_CACHE", "/abs/cache")
        assert cache.cache_root() == Path("/abs/cache")


# --- b: eviction and --clear touch only the cache's entries -----------------------------------


@needs_gcc
def test_b_eviction_keeps_the_users_files(tmp_path: Path) -> None:
    """Row b: with ``ANNSYM_CACHE`` a folder of the user's and a 1 MB limit, ``simulate``'s
    eviction deleted ``docs/data.bin`` (3 MB); the cache now evicts only entries it recorded."""
    root = tmp_path / "mixed"
    user_files(root, {"notes.txt": "mine\n", "old.so": "not the cache's\n"})
    (root / "docs").mkdir()
    (root / "docs" / "data.bin").write_bytes(os.urandom(3 * 2**20))
    before = snapshot(root)
    argv = [*SIMULATE, "--rate", "4100", "--out", str(tmp_path / "run")]
    proc = run_cli(*argv, cwd=tmp_path, cache_dir=root, env={"ANNSYM_CACHE_MAX_MB": "1"})
    assert proc.returncode == 0, proc.stderr
    after = snapshot(root)
    assert {k: after.get(k) for k in before} == before
    assert any(k.endswith(".so") and k not in before for k in after)  # the rollout it compiled
    # --clear removes the cache's entries, and only them
    proc = run_cli("cache", "--clear", cwd=tmp_path, cache_dir=root)
    assert proc.returncode == 0 and "left alone" in proc.stdout, proc.stdout + proc.stderr
    assert set(snapshot(root)) == {*before, cache.INDEX}
    assert snapshot(root)["docs/data.bin"] == before["docs/data.bin"]


def test_b_trim_and_clear_api(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """Row b, the API: ``trim`` and ``clear`` see the recorded entries only; a record that is
    not a plain path inside the cache (``..``, absolute, through a link) is never followed."""
    root = tmp_path / "cache"
    outside = tmp_path / "outside"
    user_files(outside, {"lib.so": "theirs\n", "tree/a.c": "theirs\n"})
    user_files(root, {"docs/data.bin": "x" * 4000, "user.so": "y" * 4000})
    (root / "ext").symlink_to(outside)
    monkeypatch.setenv("ANNSYM_CACHE", str(root))
    ours = root / "a_0123.so"
    ours.write_bytes(b"z" * 4000)
    cache.record(ours)
    unit = root / "generated" / "abc"
    user_files(unit, {"generated_c/manifest.json": "m" * 4000})
    (unit / "link").symlink_to(outside / "tree")  # a link inside an entry: removed, never followed
    cache.record(unit)
    with open(root / cache.INDEX, "a") as fh:  # tampered records
        fh.write("../outside/lib.so\n/abs/x\next/lib.so\next/tree\n")
    before = snapshot(outside)
    assert {e.path for e in cache.entries()} == {ours, unit}
    evicted = cache.trim(limit=0)
    assert {e.path for e in evicted} == {ours, unit} and not ours.exists() and not unit.exists()
    assert (root / "docs" / "data.bin").is_file() and (root / "user.so").is_file()
    assert snapshot(outside) == before
    ours.write_bytes(b"z")
    cache.record(ours)
    cache.clear()
    assert not ours.exists() and (root / "user.so").is_file() and snapshot(outside) == before
    assert cache.unrecorded() == ["docs", "ext", "generated", "user.so"]


# --- c: a tampered manifest or marker never leads out of the folder ----------------------------


def test_c_tampered_listing_never_deletes_outside(tmp_path: Path) -> None:
    """Row c: a ``manifest.json`` listing ``../x.txt`` or ``/abs/y.txt`` made ``generate`` delete
    both; now every listed path is resolved inside the folder (no ``..``, no absolute path, no
    link on its way) or left alone and named in a warning: CLI and API alike."""
    gen = tmp_path / "gen"
    victim = tmp_path / "victims"
    user_files(victim, {"x.txt": "x\n", "y.txt": "y\n", "z.txt": "z\n"})
    proc = run_cli(*GENERATE, "--out", str(gen), cwd=tmp_path, cache_dir=tmp_path / "cache")
    assert proc.returncode == 0, proc.stderr
    (gen / "out").symlink_to(victim)
    listed = ["../victims/x.txt", str(victim / "y.txt"), "out/z.txt", "host/../../victims/x.txt"]
    tamper(gen, *listed)
    before = snapshot(victim)
    proc = run_cli(*GENERATE, "--out", str(gen), cwd=tmp_path, cache_dir=tmp_path / "cache")
    assert proc.returncode == 0, proc.stderr
    assert snapshot(victim) == before and (gen / "out").is_symlink()
    assert "out/z.txt" in proc.stderr and "left alone" in proc.stderr
    # the API: annsym.generate(DIR, scenario)
    import annsym
    from annsym.robots import load_robot

    tamper(gen, *listed)
    annsym.generate(gen, annsym.Scenario(robot=load_robot("planar2").description))
    assert snapshot(victim) == before
    assert not set(listed) & set(json.loads((gen / MARKER).read_text())["files"])


def test_c_paths_inside() -> None:
    """Row c, the rule: only plain relative paths are accepted as listed files."""
    for bad in ("../x", "/abs", "a/../../b", "", ".", "a//b", "a/./b", "a\\..\\b", "x/.."):
        assert outdir.relative_parts(bad) is None, bad
    assert outdir.relative_parts("host/annsym.c") == ("host", "annsym.c")


# --- d: a folder holding a manifest.json is not necessarily annsym's ----------------------------


def test_d_foreign_folder_with_a_manifest_is_refused(tmp_path: Path) -> None:
    """Row d: ``generate --out webapp`` wiped a web app because it held a ``manifest.json``;
    a non-empty folder without annsym's marker is refused in one line naming it and the way
    out, and ``--force`` writes annsym's files only (the app's other files stay)."""
    web = tmp_path / "webapp"
    user_files(web, {"manifest.json": '{"name": "app"}\n', "index.html": "<html/>\n", "src/app.js": "1;\n"})
    before = snapshot(web)
    proc = run_cli(*GENERATE, "--out", "webapp", cwd=tmp_path, cache_dir=tmp_path / "cache")
    one_error(proc, "webapp", "--force", MARKER)
    assert snapshot(web) == before
    proc = run_cli(*GENERATE, "--out", "webapp", "--force", cwd=tmp_path, cache_dir=tmp_path / "cache")
    assert proc.returncode == 0, proc.stderr
    after = snapshot(web)
    assert after["index.html"] == before["index.html"] and after["src/app.js"] == before["src/app.js"]
    assert "index.html" in proc.stderr  # named in the warning


# --- e: a user's file inside a generated tree --------------------------------------------------


def test_e_users_file_inside_a_generated_tree_survives(tmp_path: Path) -> None:
    """Row e: ``gen/host/my_driver.c`` was deleted by the next ``generate --out gen`` (the
    guard checked top-level names only); it is left alone and named in a warning."""
    gen = tmp_path / "gen"
    assert run_cli(*GENERATE, "--out", "gen", cwd=tmp_path, cache_dir=tmp_path / "cache").returncode == 0
    user_files(gen, {"host/my_driver.c": "/* mine */\n", "notes/todo.md": "- a\n"})
    proc = run_cli(*GENERATE, "--out", "gen", cwd=tmp_path, cache_dir=tmp_path / "cache")
    assert proc.returncode == 0, proc.stderr
    assert (gen / "host" / "my_driver.c").read_text() == "/* mine */\n"
    assert (gen / "notes" / "todo.md").is_file()
    assert "host/my_driver.c" in proc.stderr and "notes/todo.md" in proc.stderr


# --- f: annsym build had no guard ----------------------------------------------------------------


def test_f_build_api_refuses_a_foreign_folder(tmp_path: Path) -> None:
    """Row f, the API: :func:`codegen.embedded.build.build` refuses a folder of the user's
    before any work."""
    from codegen.embedded.build import build

    fw = tmp_path / "fwproj"
    user_files(fw, {"include/board.h": "#define BOARD 1\n"})
    before = snapshot(tmp_path)
    with pytest.raises(outdir.OutputFolderError, match="fwproj"):
        build(fw, "host", "float", "speed")
    assert snapshot(tmp_path) == before


@needs_gcc
def test_f_build_refuses_then_force_keeps_the_users_header(tmp_path: Path, shared_cache: Path) -> None:
    """Row f: ``build --out fwproj`` deleted ``fwproj/include/board.h``; it is refused, and
    with ``--force`` the build writes its files beside the header, which stays."""
    fw = tmp_path / "fwproj"
    user_files(fw, {"include/board.h": "#define BOARD 1\n"})
    before = snapshot(tmp_path)
    one_error(run_cli(*BUILD, "--out", "fwproj", cwd=tmp_path, cache_dir=shared_cache), "fwproj", "--force")
    assert snapshot(tmp_path) == before
    proc = run_cli(*BUILD, "--out", "fwproj", "--force", cwd=tmp_path, cache_dir=shared_cache)
    assert proc.returncode == 0, proc.stderr
    assert (fw / "include" / "board.h").read_text() == "#define BOARD 1\n"
    assert (fw / "closed_loop").is_file() and (fw / "include" / "annsym.h").is_file()
    assert "include/board.h" in proc.stderr
    assert not list(tmp_path.glob(".*.partial"))


@needs_gcc
def test_build_with_a_relative_out(tmp_path: Path, shared_cache: Path) -> None:
    """Issue 18, item 1: ``build --out hostrel`` from a scratch folder failed for every target
    (the compiler runs in the object's folder and got relative sources)."""
    proc = run_cli(*BUILD, "--out", "hostrel", cwd=tmp_path, cache_dir=shared_cache)
    assert proc.returncode == 0, proc.stderr
    out = tmp_path / "hostrel"
    assert (out / "closed_loop").is_file() and (out / "libannsym.a").is_file() and (out / MARKER).is_file()
    assert str(tmp_path / ".hostrel.") not in (out / "build.log").read_text()  # the final paths


# --- g: the API applies the CLI's rules -------------------------------------------------------


def test_g_api_refuses_the_root_and_foreign_folders(tmp_path: Path) -> None:
    """Row g: ``annsym.generate("/")`` wrote 32 files into ``/``; the API applies the CLI's
    rules: the root (and the home folder) are refused always, a foreign folder without
    ``force``."""
    import annsym

    before = set(os.listdir("/"))
    for path in ("/", Path.home()):
        with pytest.raises(ValueError, match="refusing to write"):
            annsym.generate(path, force=True)
    assert set(os.listdir("/")) == before
    web = tmp_path / "webapp"
    user_files(web, {"index.html": "<html/>\n"})
    with pytest.raises(ValueError, match="not written by annsym"):
        annsym.generate(web)
    from codegen.generator import generate, generate_tree

    for writer in (generate, generate_tree):
        with pytest.raises(ValueError, match="not written by annsym"):
            writer(web)
    assert snapshot(web) == {"index.html": hashlib.sha256(b"<html/>\n").hexdigest()}


# --- h: a user's figure in a simulate folder -------------------------------------------------


@needs_gcc
def test_h_users_figure_survives_simulate(tmp_path: Path, shared_cache: Path) -> None:
    """Row h: ``simulate --out d`` deleted ``d/fig_final_for_paper.png`` (it matched
    ``fig*.png``). A folder of the user's is refused; inside annsym's own folder the user's
    file, and a link out of it, are left alone and named; the run's own files are replaced.
    A staging folder left by a killed run is removed by the next run (issue 17, part 3), one
    of a live run or without annsym's marker is not."""
    d = tmp_path / "d"
    user_files(d, {"fig_final_for_paper.png": "png\n"})
    one_error(run_cli(*SIMULATE, "--out", "d", cwd=tmp_path, cache_dir=shared_cache), "fig_final_for_paper.png")
    (d / "fig_final_for_paper.png").unlink()
    assert run_cli(*SIMULATE, "--out", "d", cwd=tmp_path, cache_dir=shared_cache).returncode == 0
    user_files(d, {"fig_final_for_paper.png": "png\n"})
    outside = tmp_path / "outside"
    user_files(outside, {"trajectory.csv": "theirs\n", "summary.json": "theirs\n"})
    (d / "elsewhere").symlink_to(outside)
    tamper(d, "elsewhere/trajectory.csv", "elsewhere")
    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()
    stale = {
        "killed": outdir.Marker("annsym simulate", (), None, dead.pid, socket.gethostname()),
        "live": outdir.Marker("annsym simulate", (), None, os.getpid(), socket.gethostname()),
    }
    for name, marker in stale.items():
        folder = tmp_path / f".d.{name}{outdir.STAGING_SUFFIX}"
        folder.mkdir()
        outdir.write_marker(folder, marker)
        (folder / "trajectory.csv").write_text("half\n")
    user_files(tmp_path, {".d.users.partial/keep.txt": "mine\n"})
    before = snapshot(outside)
    old_csv = (d / "trajectory.csv").read_text()
    proc = run_cli(*SIMULATE, "--out", "d", "--duration", "0.1", cwd=tmp_path, cache_dir=shared_cache)
    assert proc.returncode == 0, proc.stderr
    assert (d / "fig_final_for_paper.png").read_text() == "png\n"
    assert (d / "elsewhere").is_symlink() and snapshot(outside) == before
    assert "fig_final_for_paper.png" in proc.stderr and "elsewhere" in proc.stderr
    assert (d / "trajectory.csv").read_text() != old_csv  # its own file replaced
    assert not (tmp_path / ".d.killed.partial").exists()
    assert (tmp_path / ".d.live.partial").is_dir() and (tmp_path / ".d.users.partial" / "keep.txt").is_file()


# --- symbolic links inside an output folder -----------------------------------------------------


def test_links_out_of_an_output_folder_are_never_followed(tmp_path: Path) -> None:
    """A listed file that became a link out of the folder is neither deleted through nor
    written through: deletion leaves it, writing refuses in one line naming it."""
    outside = tmp_path / "outside"
    user_files(outside, {"Makefile": "theirs\n", "old.c": "theirs\n"})
    folder = outdir.claim(tmp_path / "out", "annsym test")
    folder.begin(["Makefile", "old.c"])
    folder.write_text("Makefile", "ours\n")
    (folder.path / "old.c").symlink_to(outside / "old.c")
    folder.finish(["Makefile"])  # old.c: listed, no longer written: a link, left alone
    assert (folder.path / "old.c").is_symlink() and (outside / "old.c").read_text() == "theirs\n"
    (folder.path / "Makefile").unlink()
    (folder.path / "Makefile").symlink_to(outside / "Makefile")
    again = outdir.claim(tmp_path / "out", "annsym test")
    with pytest.raises(outdir.OutputFolderError, match="symbolic link"):
        again.write_text("Makefile", "ours\n")
    (folder.path / "sub").symlink_to(outside)
    with pytest.raises(outdir.OutputFolderError):
        again.write_text("sub/new.c", "ours\n")
    assert sorted(p.name for p in outside.iterdir()) == ["Makefile", "old.c"]
    assert (outside / "Makefile").read_text() == "theirs\n"


def test_another_commands_folder_is_refused(tmp_path: Path) -> None:
    """A folder marked by another command (a generated tree given to ``simulate --out``) is
    refused: running one command must not delete another's files."""
    gen = outdir.claim(tmp_path / "gen", "annsym generate")
    gen.begin(["Makefile"])
    gen.write_text("Makefile", "all:\n")
    gen.finish(["Makefile"])
    with pytest.raises(outdir.OutputFolderError, match="annsym generate"):
        outdir.claim(tmp_path / "gen", "annsym simulate")
    forced = outdir.claim(tmp_path / "gen", "annsym simulate", force=True)
    forced.finish(["trajectory.csv"])
    assert (tmp_path / "gen" / "Makefile").is_file()  # never deleted: not the forced command's


# --- issue 17, part 3: two studies into one folder ----------------------------------------------


@needs_gcc
def test_a_folder_of_another_study_is_refused(tmp_path: Path, shared_cache: Path) -> None:
    """Two ``annsym study --out same`` runs with seeds 1 and 2 both exited 0 and only seed 1's
    rows remained: the second is refused (one line naming the other study), the first one's
    table is intact, and a rerun of the same study resumes."""
    (tmp_path / "small.toml").write_text(
        'samples = 2\nduration = 0.2\nsettle_time = 0.1\n[keys.payload]\ndist = "uniform"\nlow = 0.0\nhigh = 1.0\n'
    )
    argv = ["study", "--robot", "planar2", "--set", "small.toml", "--no-figures", "--quiet", "--out", "same"]
    proc = run_cli(*argv, "--seed", "1", cwd=tmp_path, cache_dir=shared_cache)
    assert proc.returncode == 0, proc.stderr
    table = (tmp_path / "same" / "study.csv").read_bytes()
    one_error(run_cli(*argv, "--seed", "2", cwd=tmp_path, cache_dir=shared_cache), "another", "seed 1")
    assert (tmp_path / "same" / "study.csv").read_bytes() == table
    proc = run_cli(*argv, "--seed", "1", cwd=tmp_path, cache_dir=shared_cache)
    assert proc.returncode == 0 and (tmp_path / "same" / "study.csv").read_bytes() == table, proc.stderr


def test_a_folder_of_output_folders_counts_as_empty(tmp_path: Path) -> None:
    """``out/`` holding only annsym's output folders (``annsym simulate``'s ``out/simulate/``, a
    staging folder) is accepted for ``annsym run``, and the subfolders are neither listed nor
    named as foreign."""
    sim = outdir.claim(tmp_path / "out" / "simulate", "annsym simulate")
    sim.finish([])
    run = outdir.claim(tmp_path / "out", "annsym run")
    assert run.finish(["report.md"]) == []
    (tmp_path / "out" / "notes.txt").write_text("mine\n")
    (tmp_path / "other").mkdir()
    (tmp_path / "other" / "notes.txt").write_text("mine\n")
    with pytest.raises(outdir.OutputFolderError, match=r"notes\.txt"):
        outdir.claim(tmp_path / "other", "annsym run")


def test_cached_tree_replaced_only_when_annsyms(tmp_path: Path) -> None:
    """``codegen/host.py``'s cached trees: an unfinished tree is removed before its replacement
    only when it carries annsym's marker; any other folder in its place is an error, kept."""
    from codegen.host import _remove_tree

    ours = outdir.claim(tmp_path / "ours", "annsym generate")
    ours.begin(["Makefile"])
    _remove_tree(tmp_path / "ours")
    assert not (tmp_path / "ours").exists()
    user_files(tmp_path, {"theirs/notes.txt": "mine\n"})
    with pytest.raises(cache.CacheError, match="not a tree annsym generated"):
        _remove_tree(tmp_path / "theirs")
    assert (tmp_path / "theirs" / "notes.txt").is_file()


@pytest.mark.parametrize(
    "argv",
    [
        GENERATE,
        BUILD,
        SIMULATE,
        ["run", "--robot", "planar2", "--duration", "0.2", "--qemu-seconds", "0"],
        ["study", "--robot", "planar2", "--samples", "2", "--duration", "0.2", "--no-figures"],
    ],
    ids=lambda argv: argv[0],
)
def test_every_writer_refuses_a_folder_of_the_users(tmp_path: Path, argv: list[str]) -> None:
    """Rows d–h for every command that writes a folder: a non-empty folder annsym did not
    write is refused in one line before any work, and nothing in the sandbox changes."""
    user_files(tmp_path / "mine", {"notes.txt": "mine\n", "sub/data.csv": "1,2\n"})
    before = snapshot(tmp_path)
    one_error(run_cli(*argv, "--out", "mine", cwd=tmp_path, cache_dir=tmp_path / "cache"), "mine", "--force")
    assert snapshot(tmp_path) == before


def test_the_marker_is_written_first_and_versioned(tmp_path: Path) -> None:
    """The marker lists a run's files before they are written, so a run killed half-way still
    names what it left (the next run removes it); a marker of another format is refused, never
    guessed at."""
    first = outdir.claim(tmp_path / "out", "annsym generate")
    first.begin(["a.c", "b.c"])
    assert json.loads((tmp_path / "out" / MARKER).read_text())["files"] == ["a.c", "b.c"]
    first.write_text("a.c", "int a;\n")  # ... and the run is killed here
    again = outdir.claim(tmp_path / "out", "annsym generate")
    assert again.listed == {"a.c", "b.c"}
    again.finish(["c.c"])
    assert not (tmp_path / "out" / "a.c").exists()
    data = json.loads((tmp_path / "out" / MARKER).read_text())
    (tmp_path / "out" / MARKER).write_text(json.dumps(data | {"format": 99}))
    with pytest.raises(outdir.OutputFolderError, match="format 99"):
        outdir.claim(tmp_path / "out", "annsym generate")


def test_an_out_with_dotdot_creates_no_folder_on_its_way(tmp_path: Path) -> None:
    """``--out missing/../o`` left an empty ``missing/`` (the hostile corpus's cases): ``..`` is
    taken as the system takes it where the folders exist (through a link) and dropped with the
    name before it where they do not; a path without ``..`` is kept as written."""
    real = Path(os.path.realpath(tmp_path))
    (real / "real" / "sub").mkdir(parents=True)
    (real / "link").symlink_to(real / "real" / "sub")
    assert outdir.absolute(real / "link" / ".." / "o") == real / "real" / "o"
    assert outdir.absolute(real / "missing" / ".." / "o") == real / "o"
    assert outdir.absolute(real / "link") == real / "link"
    assert outdir.out_path("gen") == Path("gen") and outdir.out_path("a/../gen") == Path(os.path.realpath(".")) / "gen"
    folder = outdir.claim(real / "missing" / ".." / "o", "annsym test")
    folder.finish(["a.txt"])
    assert folder.path == real / "o" and not (real / "missing").exists()
