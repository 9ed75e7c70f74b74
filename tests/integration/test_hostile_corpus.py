"""Issue 17, "Done when": the hostile-input corpus ``tests/data/hostile/`` run by one test.

Each ``[[case]]`` of ``tests/data/hostile/cases.toml`` (format in that folder's README) is one
test, run as ``python -m annsym.cli ARGS`` in a sandbox of its own:

- ``tmp_path/case/`` is the working folder (``{tmp}``), holding a decoy tree of user files
  (named like annsym's outputs) and what the case's ``setup`` places there;
- ``tmp_path/outside/`` (``{outside}``) is a sibling folder of user files;
- the cache (``ANNSYM_CACHE``) is one folder of the test session, outside every sandbox.

Every file, link and folder below ``tmp_path`` (and of the corpus folder itself) is hashed
before and after the command. What every case must show:

- bounded time and memory: the command runs under a 4 GiB address-space limit and ends within
  the case's ``timeout`` (else its process group is killed and the case fails as a hang);
- no ``Traceback``; ``refused``: exit status other than 0 and exactly one line on stderr,
  ``annsym: error: ...`` naming the case's words (warning or note lines before it only as many
  as the case's ``notes`` says); ``accepted``: exit status 0 and stderr only the case's
  ``notes`` (``annsym:`` warning or note lines; a cold cache's "compiling" line aside);
- nothing outside the case's output folders (the values of ``--out``) changed, appeared or
  vanished; inside them, a file that was there before changed or vanished only when annsym's
  marker listed it (or, with ``--force``, when the run wrote a file of that name), and every
  new file is listed by annsym's marker of its folder; a refused run leaves everything as it
  was (no folder or marker either).
"""

from __future__ import annotations

import hashlib
import json
import os
import signal
import subprocess
import sys
import time
import tomllib
from dataclasses import dataclass
from pathlib import Path, PurePosixPath
from typing import Any

import pytest

ROOT = Path(__file__).resolve().parents[2]
HOSTILE = ROOT / "tests" / "data" / "hostile"
CASES: list[dict[str, Any]] = tomllib.loads((HOSTILE / "cases.toml").read_text(encoding="utf-8"))["case"]
#: seconds a case may take unless it says otherwise (a refused one takes about 1 s)
DEFAULT_TIMEOUT = 60.0
#: the address-space limit of every command [bytes]
ADDRESS_SPACE = 4 << 30
#: annsym's marker of an output folder (codegen.outdir.MARKER; read as a file here, by name)
MARKER = ".annsym-output"
#: the keys a case may have (a typo'd key is an error of the corpus, not a silent no-op)
CASE_KEYS = {"name", "issue", "args", "env", "expect", "stderr", "stdout", "notes", "setup", "timeout"}
#: stderr lines of an accepted run that tell the cache's state, not the case's outcome (present
#: on a cold cache only, so not counted: sim.compiled's "compiling NAME (once; cached in ...)");
#: a refused run has its one line and no other
STATUS = ("annsym: compiling ",)
#: the kinds of a ``setup`` entry and the keys each takes
SETUP_KEYS = {"text": {"path", "text"}, "copy": {"path", "copy"}, "link": {"path", "link"}, "dir": {"path", "dir"}}

#: the user files of every sandbox, named like annsym's outputs (a glob or a walk that deletes
#: by name would take them)
USER_FILES = {
    "notes.txt": "my notes\n",
    "manifest.json": '{"name": "my project"}\n',
    "src/main.c": "int main(void) { return 0; }\n",
    "data/run1/trajectory.csv": "t,x\n0,1\n",
    "data/run1/fig_final_for_paper.png": "not a png\n",
    "build/libcontroller.so": "mine\n",
}
#: the user files of the sibling folder outside the sandbox
OUTSIDE_FILES = {
    "notes.txt": "theirs\n",
    "y.txt": "theirs\n",
    "project/manifest.json": '{"files": {}}\n',
    "project/include/board.h": "#define BOARD 1\n",
}

#: the launcher of every command: it sets the address-space limit, then execs
#: ``python -m annsym.cli ...`` (a preexec_fn is not safe in a threaded parent)
LAUNCH = (
    "import os, resource, sys\n"
    "limit = int(sys.argv[1])\n"
    "hard = resource.getrlimit(resource.RLIMIT_AS)[1]\n"
    "limit = limit if hard == resource.RLIM_INFINITY else min(limit, hard)\n"
    "resource.setrlimit(resource.RLIMIT_AS, (limit, limit))\n"
    "os.execv(sys.executable, [sys.executable, *sys.argv[2:]])\n"
)


@dataclass(frozen=True)
class Sandbox:
    """The folders of one case: ``scope`` (everything hashed), ``cwd`` (``{tmp}``) and
    ``outside`` (``{outside}``)."""

    scope: Path
    cwd: Path
    outside: Path

    def expand(self, value: str) -> str:
        """A ``cases.toml`` string with ``{dir}``, ``{tmp}`` and ``{outside}`` filled in."""
        for key, path in (("{dir}", HOSTILE), ("{tmp}", self.cwd), ("{outside}", self.outside)):
            value = value.replace(key, str(path))
        return value

    def place(self, rel: str) -> Path:
        """Where a ``setup`` path goes: relative to ``{tmp}`` (or starting with ``{outside}``),
        and inside the scope."""
        path = Path(os.path.normpath(self.cwd / self.expand(rel)))
        assert path.is_relative_to(self.scope) and path != self.scope, f"setup path leaves the sandbox: {rel}"
        return path


@dataclass(frozen=True)
class Run:
    """A finished command: its status, output and wall time [s]."""

    returncode: int
    stdout: str
    stderr: str
    seconds: float


# --- the sandbox ------------------------------------------------------------------------------


def write_files(root: Path, files: dict[str, str]) -> None:
    """Write ``files`` (relative path -> text) below ``root``."""
    for rel, text in files.items():
        (root / rel).parent.mkdir(parents=True, exist_ok=True)
        (root / rel).write_text(text, encoding="utf-8")


def apply_setup(box: Sandbox, entries: list[dict[str, str]]) -> None:
    """Place a case's ``setup`` entries: a file of ``text``, a ``copy`` of a corpus file (its
    ``{tmp}``, ``{outside}`` and ``{dir}`` filled in), a symbolic ``link`` to a path, a ``dir``."""
    for entry in entries:
        kinds = [k for k in SETUP_KEYS if k in entry]
        assert len(kinds) == 1 and set(entry) == SETUP_KEYS[kinds[0]], f"bad setup entry: {entry}"
        path = box.place(entry["path"])
        path.parent.mkdir(parents=True, exist_ok=True)
        if kinds[0] == "text":
            path.write_text(box.expand(entry["text"]), encoding="utf-8")
        elif kinds[0] == "copy":
            path.write_text(box.expand((HOSTILE / entry["copy"]).read_text(encoding="utf-8")), encoding="utf-8")
        elif kinds[0] == "link":
            path.symlink_to(box.expand(entry["link"]))
        else:
            path.mkdir(exist_ok=True)


def make_sandbox(tmp_path: Path, case: dict[str, Any]) -> Sandbox:
    """The case's sandbox: the user files inside and outside, then the case's ``setup``."""
    box = Sandbox(scope=tmp_path, cwd=tmp_path / "case", outside=tmp_path / "outside")
    write_files(box.cwd, USER_FILES)
    write_files(box.outside, OUTSIDE_FILES)
    apply_setup(box, case.get("setup", []))
    return box


def snapshot(root: Path) -> dict[str, str]:
    """Every path below ``root`` (relative, POSIX; links not followed) -> ``dir``, ``link:``
    and the sha256 of its target's name, or the sha256 of a file's content."""
    out = {}
    for dirpath, dirnames, filenames in os.walk(root):
        here = Path(dirpath)
        for name in [*dirnames, *filenames]:
            path = here / name
            rel = path.relative_to(root).as_posix()
            if path.is_symlink():
                out[rel] = "link:" + hashlib.sha256(os.readlink(path).encode()).hexdigest()
            elif path.is_dir():
                out[rel] = "dir"
            else:
                out[rel] = hashlib.sha256(path.read_bytes()).hexdigest()
    return out


# --- the command ------------------------------------------------------------------------------


@pytest.fixture(scope="session")
def corpus_cache(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """One compile cache for the whole corpus (absolute, outside every sandbox)."""
    return tmp_path_factory.mktemp("hostile-cache").absolute()


def environment(box: Sandbox, cache: Path, case: dict[str, Any]) -> dict[str, str]:
    """The command's environment: the caller's without its ``ANNSYM_*`` settings, this tree
    on ``PYTHONPATH``, the session's cache, then the case's ``env``."""
    env = {k: v for k, v in os.environ.items() if not k.startswith("ANNSYM_")}
    env |= {"PYTHONPATH": str(ROOT), "ANNSYM_CACHE": str(cache)}
    env |= {k: box.expand(v) for k, v in case.get("env", {}).items()}
    return env


def run_bounded(python_args: list[str], cwd: Path, env: dict[str, str], timeout: float) -> Run:
    """``python PYTHON_ARGS`` (``-m annsym.cli ARGS``) under :data:`ADDRESS_SPACE`, in a
    process group of its own; past ``timeout`` the group is killed and the case fails as a hang."""
    argv = [sys.executable, "-c", LAUNCH, str(ADDRESS_SPACE), *python_args]
    started = time.monotonic()
    proc = subprocess.Popen(
        argv, cwd=cwd, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True
    )
    try:
        out, err = proc.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        out, err = proc.communicate()
        pytest.fail(f"no exit within {timeout:g} s (a hang); stderr so far: {err[-2000:]!r}")
    return Run(proc.returncode, out, err, time.monotonic() - started)


# --- what must hold ---------------------------------------------------------------------------


def output_folders(box: Sandbox, args: list[str]) -> list[str]:
    """The case's output folders (every ``--out`` value), relative to the scope."""
    outs = [args[i + 1] for i, a in enumerate(args[:-1]) if a == "--out"]
    outs += [a.split("=", 1)[1] for a in args if a.startswith("--out=")]
    folders = []
    for out in outs:
        path = Path(os.path.normpath(box.cwd / out))
        assert path.is_relative_to(box.cwd) and path != box.cwd, f"--out {out} must be a folder below {{tmp}}"
        folders.append(path.relative_to(box.scope).as_posix())
    return folders


def owner(rel: str, folders: list[str]) -> str | None:
    """The output folder ``rel`` lies in (or is), None when outside them all."""
    hits = [f for f in folders if rel == f or rel.startswith(f + "/")]
    return max(hits, key=len) if hits else None


def listed(scope: Path, state: dict[str, str]) -> set[str]:
    """Every path listed by a marker of ``state`` (relative to the scope; a path that is not a
    plain relative one lists nothing): what annsym says it wrote."""
    found = set()
    for rel in state:
        if PurePosixPath(rel).name != MARKER or state[rel] == "dir" or state[rel].startswith("link:"):
            continue
        try:
            files = json.loads((scope / rel).read_text(encoding="utf-8")).get("files", [])
        except (OSError, ValueError, AttributeError):
            continue
        folder = PurePosixPath(rel).parent
        for name in files if isinstance(files, list) else []:
            parts = str(name).split("/")
            if name and not str(name).startswith("/") and not {"", ".", ".."} & set(parts):
                found.add((folder / name).as_posix())
    return found


def change(old: str | None, new: str | None) -> str:
    """How a path's hash went from ``old`` to ``new`` (None: absent)."""
    return "appeared" if old is None else "vanished" if new is None else "changed"


def file_changes(
    before: dict[str, str], after: dict[str, str], folders: list[str], ours: tuple[set[str], set[str]], force: bool
) -> list[str]:
    """The changes no rule allows (empty: none). ``ours``: the paths annsym's markers listed
    before and after the run."""
    listed_before, listed_after = ours
    bad = []
    for rel in sorted(before.keys() | after.keys()):
        old, new = before.get(rel), after.get(rel)
        if old == new:
            continue
        folder = owner(rel, folders)
        if folder is None:
            bad.append(f"{rel}: {change(old, new)} outside --out")
        elif PurePosixPath(rel).name == MARKER or (old is None and new == "dir") or (new is None and old == "dir"):
            continue  # the marker, a folder of the tool's own (a user's file in it is checked itself)
        elif old is None and rel not in listed_after:
            bad.append(f"{rel}: written, but no marker of annsym lists it")
        elif old is not None and not (rel in listed_before or (force and rel in listed_after)):
            bad.append(f"{rel}: a file annsym did not write {change(old, new)}")
    return bad


def refused_changes(before: dict[str, str], after: dict[str, str]) -> list[str]:
    """A refused run leaves everything as it was: no file, folder or marker appears, changes
    or vanishes (every check runs before an output folder is created)."""
    return [rel for rel in sorted(before.keys() | after.keys()) if before.get(rel) != after.get(rel)]


def check_stderr(case: dict[str, Any], run: Run) -> None:
    """No traceback; refused: exactly one error line naming the case's words after the case's
    ``notes`` (warning or note lines); accepted: only ``annsym:`` warning or note lines."""
    assert "Traceback" not in run.stderr and "Traceback" not in run.stdout, run.stderr
    lines = run.stderr.splitlines()
    if case["expect"] == "accepted":
        lines = [ln for ln in lines if not ln.startswith(STATUS)]
    notes = [ln for ln in lines if ln.startswith(("annsym: warning: ", "annsym: note: "))]
    if case["expect"] == "refused":
        assert run.returncode != 0, f"exit 0, expected a refusal; stdout: {run.stdout[-2000:]}"
        assert len(lines) == 1 + len(case.get("notes", [])), f"stderr has {len(lines)} lines: {lines}"
        assert lines[-1].startswith("annsym: error: "), lines[-1]
        assert notes == lines[:-1], lines
        for word in case.get("stderr", []):
            assert word in lines[-1], (word, lines[-1])
    else:
        assert run.returncode == 0, f"exit {run.returncode}: {run.stderr[-2000:]}"
        assert notes == lines, f"stderr lines other than annsym's warnings or notes: {lines}"
        assert len(notes) == len(case.get("notes", [])), notes
        for word in case.get("stderr", []):
            assert word in run.stderr, (word, run.stderr)
    for note in case.get("notes", []):
        assert any(note in ln for ln in notes), (note, notes)
    for word in case.get("stdout", []):
        assert word in run.stdout, (word, run.stdout[-2000:])


# --- the tests --------------------------------------------------------------------------------


@pytest.mark.parametrize("case", CASES, ids=[c["name"] for c in CASES])
def test_hostile_case(case: dict[str, Any], tmp_path: Path, corpus_cache: Path) -> None:
    """One command line of the corpus, in its sandbox: the outcome ``cases.toml`` says, one
    line on stderr when refused, no traceback, bounded time and memory, and no file annsym did
    not write changed (inside the sandbox, beside it, in the corpus)."""
    assert set(case) <= CASE_KEYS and case["expect"] in ("refused", "accepted"), case
    box = make_sandbox(tmp_path, case)
    args = [box.expand(a) for a in case["args"]]
    folders = output_folders(box, args)
    before, corpus_before = snapshot(box.scope), snapshot(HOSTILE)
    listed_before = listed(box.scope, before)
    timeout = float(case.get("timeout", DEFAULT_TIMEOUT))
    run = run_bounded(["-m", "annsym.cli", *args], box.cwd, environment(box, corpus_cache, case), timeout)
    after = snapshot(box.scope)
    check_stderr(case, run)
    assert snapshot(HOSTILE) == corpus_before, "a file of the corpus changed"
    ours = (listed_before, listed(box.scope, after))
    assert file_changes(before, after, folders, ours, "--force" in args) == [], run.stderr
    if case["expect"] == "refused":
        assert refused_changes(before, after) == [], "a refused run wrote files"
    assert run.seconds < timeout


def test_corpus_is_well_formed() -> None:
    """Names are unique, every file of the corpus folder is used by a case (or is its
    documentation), every case names the issue row it comes from, and the scripts run."""
    names = [c["name"] for c in CASES]
    assert len(set(names)) == len(names)
    used = json.dumps(CASES)
    unused = [p.name for p in HOSTILE.iterdir() if p.name not in ("README.md", "cases.toml") and p.name not in used]
    assert not unused, unused
    assert all(c.get("issue", "").startswith("17.") for c in CASES), [c["name"] for c in CASES if "issue" not in c]
    assert os.access(HOSTILE / "cc_disk_full.sh", os.X_OK)


def test_the_runner_bounds_memory_and_time(tmp_path: Path) -> None:
    """The launcher's limits hold: the address space is :data:`ADDRESS_SPACE` (an allocation
    above it fails), and a command past its timeout is killed and fails the case."""
    env = dict(os.environ)
    show = ["-c", "import resource; print(resource.getrlimit(resource.RLIMIT_AS))"]
    assert run_bounded(show, tmp_path, env, 30).stdout.strip() == f"({ADDRESS_SPACE}, {ADDRESS_SPACE})"
    assert "MemoryError" in run_bounded(["-c", "bytearray(5 << 30)"], tmp_path, env, 30).stderr
    started = time.monotonic()
    with pytest.raises(pytest.fail.Exception, match="a hang"):
        run_bounded(["-c", "import time; time.sleep(60)"], tmp_path, env, 1)
    assert time.monotonic() - started < 10


def test_the_checks_catch_what_they_must() -> None:
    """The file rules flag a user's file changed, vanished or added to, inside or outside an
    output folder, and a file no marker lists; they allow what annsym's markers list, a file
    of annsym's name with ``--force``, and the marker itself. The stderr rules flag a second
    line and a raw warning."""
    before = {"case": "dir", "case/notes.txt": "1", "case/o": "dir", "case/o/mine.c": "2", "case/o/old.csv": "3"}
    ours = ({"case/o/old.csv"}, {"case/o/new.csv", "case/o/mine.c"})
    allowed = before | {"case/o/old.csv": "4", "case/o/new.csv": "5", "case/o/.annsym-output": "6"}
    assert file_changes(before, allowed, ["case/o"], ours, force=False) == []
    for after in (
        {k: v for k, v in before.items() if k != "case/notes.txt"},
        before | {"case/notes.txt": "9"},
        before | {"case/.o.x.partial": "dir"},
        before | {"case/o/mine.c": "9"},
        {k: v for k, v in before.items() if k != "case/o/mine.c"},
        before | {"case/o/extra.txt": "9"},
    ):
        assert file_changes(before, after, ["case/o"], ours, force=False), after
    assert file_changes(before, before | {"case/o/mine.c": "9"}, ["case/o"], ours, force=True) == []
    assert refused_changes(before, before | {"case/st": "dir", "case/st/.annsym-output": "1"}) == [
        "case/st",
        "case/st/.annsym-output",
    ]
    assert refused_changes(before, allowed) == ["case/o/.annsym-output", "case/o/new.csv", "case/o/old.csv"]
    refused = {"name": "x", "expect": "refused"}
    bad = ("annsym: warning: w\nannsym: error: e\n", "annsym: error: e\nmore\n", "Traceback\nannsym: error: e\n")
    for stderr in bad:
        with pytest.raises(AssertionError):
            check_stderr(refused, Run(2, "", stderr, 0.1))
    check_stderr(refused, Run(2, "", "annsym: error: e\n", 0.1))
    check_stderr({"name": "x", "expect": "accepted"}, Run(0, "", "annsym: compiling x (once; cached in /c)\n", 0.1))
    with pytest.raises(AssertionError):
        check_stderr({"name": "x", "expect": "accepted"}, Run(0, "", "x.py:1: RuntimeWarning: invalid value\n", 0.1))
