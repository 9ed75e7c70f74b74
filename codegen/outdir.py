"""Output folders: annsym writes only into folders it created and marked, and deletes only
what it can prove it wrote.

A folder is annsym's when it holds the marker :data:`MARKER` (``.annsym-output``, JSON): the
format version, the command that wrote the folder and the relative paths of every file it
wrote there. The marker is written first, before any other file, and lists a file before the
file is written, so that a run killed half-way still names what it left.

The rules every writer follows (through :func:`claim` or :func:`staged`):

- a new or empty folder is created and marked; a folder with the marker is reused; a folder
  that is not empty and has no marker is refused (:class:`OutputFolderError`, one line naming
  it and the way out), unless ``force``: then the tool writes its own files into it, replacing
  files of the same names, and never touches any other file. The file system root and the home
  folder are refused always;
- only paths listed in the marker are ever deleted (an earlier run's files that this run does
  not write), and only when the listed path is a plain relative path (no ``..``, not absolute),
  no folder on its way is a symbolic link, and it is a regular file: a symbolic link is never
  followed, neither to delete nor to write;
- every other file in the folder is left alone and named in a warning; a subfolder holding a
  marker of its own is another output folder (e.g. ``annsym run``'s ``simulate/``) and is
  neither scanned nor touched.

:func:`staged` writes a run into a hidden sibling ``.NAME.XXXX.partial`` (marked with the pid
and host of the run) and moves the files in when the run completes; a sibling left behind by a
killed run (its pid gone) is removed by the next run into the same folder.
"""

from __future__ import annotations

import glob
import json
import os
import shutil
import socket
import stat
import sys
import tempfile
from collections.abc import Iterable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path, PurePosixPath
from typing import Any

#: The marker file of an output folder (and of a staging folder).
MARKER = ".annsym-output"
#: The marker's format version; a marker of another version is refused, never guessed at.
FORMAT = 1
#: Suffix of the hidden staging siblings of :func:`staged`.
STAGING_SUFFIX = ".partial"
#: How many paths a warning or an error names before "...".
SHOWN = 5


class OutputFolderError(ValueError):
    """A folder annsym may not write into (or a path in it it may not touch); one line."""


@dataclass(frozen=True)
class Marker:
    """The content of a marker: ``command`` that wrote the folder, ``files`` (relative POSIX
    paths) it wrote, ``identity`` of what the folder holds (e.g. which study; None: any run of
    the command), ``pid``/``host`` of the run for a staging folder (None otherwise)."""

    command: str
    files: tuple[str, ...] = ()
    identity: str | None = None
    pid: int | None = None
    host: str | None = None

    def text(self) -> str:
        """The marker file's text: sorted keys, one file per line, a banner first."""
        data: dict[str, Any] = {
            "_banner": f"generated — do not edit: this folder was written by `{self.command}`; "
            "annsym deletes only the files listed here",
            "command": self.command,
            "files": sorted(set(self.files)),
            "format": FORMAT,
        }
        if self.identity is not None:
            data["identity"] = self.identity
        if self.pid is not None:
            data["pid"], data["host"] = self.pid, self.host
        return json.dumps(data, indent=2, sort_keys=True, ensure_ascii=False) + "\n"


def warn(message: str) -> None:
    """One warning line on stderr (``annsym: warning: ...``)."""
    print(f"annsym: warning: {message}", file=sys.stderr)


def _shown(names: list[str]) -> str:
    return ", ".join(names[:SHOWN]) + (f", ... ({len(names)} in all)" if len(names) > SHOWN else "")


def read_marker(folder: Path, label: str = "output folder") -> Marker | None:
    """The marker of ``folder`` (None: it has none). A marker that is a link, unreadable, not
    of :data:`FORMAT` or malformed raises :class:`OutputFolderError` naming it."""
    path = Path(folder) / MARKER
    try:
        st = path.lstat()
    except FileNotFoundError:
        return None
    except OSError as exc:
        raise OutputFolderError(f"{label}: cannot read {path}: {exc.strerror or exc}") from exc
    if not stat.S_ISREG(st.st_mode):
        raise OutputFolderError(f"{label}: {path} is not a regular file; remove it (annsym does not follow links)")
    try:
        data = json.loads(path.read_text())
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise OutputFolderError(f"{label}: {path} is unreadable or not annsym's marker ({exc})") from exc
    if not isinstance(data, dict) or data.get("format") != FORMAT:
        version = data.get("format") if isinstance(data, dict) else None
        raise OutputFolderError(
            f"{label}: {path} has format {version!r}, this annsym writes format {FORMAT}; "
            "use the annsym that wrote the folder, or a new folder"
        )
    files = data.get("files", [])
    if not isinstance(files, list) or not all(isinstance(f, str) for f in files):
        raise OutputFolderError(f"{label}: {path}: 'files' must be a list of relative paths")
    pid = data.get("pid")
    return Marker(
        command=str(data.get("command", "")),
        files=tuple(files),
        identity=data.get("identity") if isinstance(data.get("identity"), str) else None,
        pid=pid if isinstance(pid, int) else None,
        host=data.get("host") if isinstance(data.get("host"), str) else None,
    )


def write_marker(folder: Path, marker: Marker) -> None:
    """Write ``marker`` into ``folder`` atomically (never through a link)."""
    path = Path(folder) / MARKER
    if path.is_symlink():
        raise OutputFolderError(f"{path} is a symbolic link; remove it (annsym does not write through links)")
    tmp = path.with_name(f"{MARKER}.{os.getpid()}.tmp")
    tmp.write_text(marker.text())
    os.replace(tmp, path)


def relative_parts(rel: str) -> tuple[str, ...] | None:
    """The components of ``rel`` when it is a plain relative path (not absolute, no ``..``,
    ``.`` or empty component, no backslash); else None."""
    if not isinstance(rel, str) or not rel or "\\" in rel or "\0" in rel:
        return None
    pure = PurePosixPath(rel)
    if pure.is_absolute() or rel.startswith("/"):
        return None
    parts = tuple(rel.split("/"))
    if any(p in ("", ".", "..") for p in parts):
        return None
    return parts


def inside(folder: Path, rel: str) -> Path | None:
    """``folder/rel`` when ``rel`` is a plain relative path and no folder between ``folder`` and
    the path's last component is a symbolic link or other than a folder (so the path cannot
    lead out of ``folder``); else None. The last component itself may be anything."""
    parts = relative_parts(rel)
    if parts is None:
        return None
    here = Path(folder)
    for part in parts[:-1]:
        here = here / part
        try:
            st = here.lstat()
        except FileNotFoundError:
            break  # the rest does not exist yet: nothing on the way can be a link
        except OSError:
            return None
        if not stat.S_ISDIR(st.st_mode):
            return None
    return Path(folder).joinpath(*parts)


def _is_regular(path: Path) -> bool:
    try:
        return stat.S_ISREG(path.lstat().st_mode)
    except OSError:
        return False


def _mkdirs(folder: Path, parts: tuple[str, ...], label: str) -> None:
    """Create the folders ``parts`` below ``folder`` one by one, refusing links and files."""
    here = folder
    for part in parts:
        here = here / part
        try:
            st = here.lstat()
        except FileNotFoundError:
            here.mkdir()
            continue
        if not stat.S_ISDIR(st.st_mode):
            kind = "a symbolic link" if stat.S_ISLNK(st.st_mode) else "not a folder"
            raise OutputFolderError(f"{label}: {here} is {kind}; annsym does not write through it: remove or rename it")


def _walk_files(folder: Path) -> Iterator[str]:
    """Relative paths of the files and links below ``folder`` (links not followed), skipping
    :data:`MARKER` at the top and every subfolder holding a marker of its own."""
    for dirpath, dirnames, filenames in os.walk(folder):
        here = Path(dirpath)
        rel = here.relative_to(folder)
        links = sorted(d for d in dirnames if (here / d).is_symlink())  # listed, never entered
        dirnames[:] = sorted(d for d in dirnames if d not in links and not (here / d / MARKER).exists())
        for name in sorted([*filenames, *links]):
            if here == folder and name == MARKER:
                continue
            yield (rel / name).as_posix()


def _marked_subfolder(path: Path) -> bool:
    """``path`` is a folder (not a link) holding a marker: an output or staging folder of annsym
    (``out/simulate/`` in ``out/``), which a folder may hold and still count as empty."""
    return path.is_dir() and not path.is_symlink() and (path / MARKER).is_file()


def absolute(path: Path | str) -> Path:
    """``path`` made absolute, its ``..`` taken as the system takes them where the folders
    exist (through links) and dropped with the name before them where they do not: a folder
    is never created only to be left (``--out new/../out`` made an empty ``new/``). A path
    without ``..`` is kept as written (its links are not resolved)."""
    path = Path(path).expanduser().absolute()
    if ".." not in path.parts:
        return path
    if path.name == "..":
        return Path(os.path.realpath(path))
    return Path(os.path.realpath(path.parent)) / path.name


def out_path(text: str) -> Path:
    """The ``type`` of every ``--out`` option: the path as written, save one with ``..``, which
    is made :func:`absolute` (so that every later use of it names the folder :func:`claim`
    checked, and no folder on its way is created)."""
    path = Path(text)
    return absolute(path) if ".." in path.parts else path


def _refused_always(path: Path) -> bool:
    """The file system root and the home folder are never output folders."""
    home = Path.home().absolute()
    return path == Path(path.anchor) or path in (home, home.resolve())


@dataclass
class OutputFolder:
    """An output folder annsym may write into (see :func:`claim`): ``path`` (absolute),
    ``command`` writing it, ``listed`` the files an earlier run listed in its marker."""

    path: Path
    command: str
    label: str = "output folder"
    listed: frozenset[str] = frozenset()
    identity: str | None = None
    _begun: bool = field(default=False, repr=False)

    def begin(self, files: Iterable[str] = ()) -> None:
        """Create the folder if needed and write the marker first, listing ``files`` (those this
        run is about to write) beside the files an earlier run listed."""
        try:
            self.path.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise OutputFolderError(f"{self.label}: cannot create {self.path}: {exc.strerror or exc}") from exc
        files = set(files)
        bad = sorted(f for f in files if relative_parts(f) is None)
        if bad:
            raise ValueError(f"not a relative path inside the output folder: {bad[0]!r}")
        self.listed = frozenset(self.listed | files)
        write_marker(self.path, Marker(self.command, tuple(self.listed), self.identity))
        self._begun = True

    def check_target(self, rel: str) -> Path:
        """Where ``rel`` would be written, checked without writing anything: inside the folder,
        no link or file on its way, itself absent or a regular file (:class:`OutputFolderError`
        otherwise)."""
        path = inside(self.path, rel)
        if path is None:
            raise OutputFolderError(f"{self.label}: {self.path / rel} leads out of {self.path} (a link on its way)")
        try:
            st = path.lstat()
        except FileNotFoundError:
            return path
        if not stat.S_ISREG(st.st_mode):
            kind = "a symbolic link" if stat.S_ISLNK(st.st_mode) else "not a regular file"
            raise OutputFolderError(f"{self.label}: {path} is {kind}; annsym does not write through it: remove it")
        return path

    def target(self, rel: str) -> Path:
        """Where ``rel`` is written (:meth:`check_target`), its folders created. Lists ``rel`` in
        the marker first if need be."""
        self.check_target(rel)
        if not self._begun or rel not in self.listed:
            self.begin([rel])
        parts = relative_parts(rel) or ()
        _mkdirs(self.path, parts[:-1], self.label)
        return self.check_target(rel)

    def write_text(self, rel: str, text: str, *, if_changed: bool = True) -> Path:
        """Write ``text`` to ``rel`` (unchanged files are not rewritten when ``if_changed``)."""
        path = self.target(rel)
        if not (if_changed and path.is_file() and path.read_text() == text):
            path.write_text(text)
        return path

    def finish(self, written: Iterable[str], *, replace: bool = True) -> list[str]:
        """End a run that wrote ``written``. With ``replace``, the files an earlier run listed
        and this one did not write are deleted (when :func:`inside` the folder and regular
        files; others are named in a warning) and the marker lists ``written`` only; without,
        the marker lists both. Files in the folder that no marker lists are left alone and named
        in a warning. Returns those left-alone paths."""
        written = set(written)
        if not self._begun:
            self.begin(written)
        kept = set()
        if replace:
            refused = []
            for rel in sorted(self.listed - written):
                path = inside(self.path, rel)
                if path is None or ((path.exists() or path.is_symlink()) and not _is_regular(path)):
                    refused.append(rel)
                    continue
                path.unlink(missing_ok=True)
                _prune(self.path, path.parent)
            if refused:
                warn(
                    f"left alone in {self.path} (listed by an earlier run, but not a file inside it): {_shown(refused)}"
                )
        else:
            kept = set(self.listed)
        self.listed = frozenset(written | kept)
        write_marker(self.path, Marker(self.command, tuple(self.listed), self.identity))
        foreign = [rel for rel in _walk_files(self.path) if rel not in self.listed and not _temporary(rel)]
        if foreign:
            warn(f"left alone in {self.path} (not written by annsym): {_shown(foreign)}")
        return foreign


def _temporary(rel: str) -> bool:
    """A temporary file of a write under way (``NAME.<pid>.tmp``, the marker's own)."""
    return rel.endswith(".tmp") and rel.rsplit("/", 1)[-1].startswith(MARKER)


def _prune(folder: Path, here: Path) -> None:
    """Remove ``here`` and its parents up to (not including) ``folder`` while they are empty."""
    while here != folder and folder in here.parents:
        try:
            here.rmdir()
        except OSError:
            return
        here = here.parent


def kind(command: str) -> str:
    """What a command writes, for comparing folders: its program and subcommand (``annsym
    simulate``, ``python -m sim.claims``)."""
    words = command.split()
    return " ".join(words[:3] if words[:2] == ["python", "-m"] else words[:2])


def claim(
    path: Path | str,
    command: str,
    *,
    force: bool = False,
    label: str = "output folder",
    identity: str | None = None,
) -> OutputFolder:
    """Check that annsym may write into ``path`` for ``command`` (nothing is written yet).

    A new folder, an empty one (or holding only annsym's output folders, e.g. ``out/`` holding
    ``out/simulate/``) or one whose :data:`MARKER` is of the same command (:func:`kind`) is
    accepted; a non-empty folder without a marker, or one written by another
    command, is refused unless ``force`` (then no file of the other is ever deleted).
    ``identity`` names what the folder holds (e.g. which study): a folder of another identity
    is refused unless ``force``. Errors are :class:`OutputFolderError` starting with ``label``
    (e.g. ``--out``)."""
    path = absolute(path)
    if _refused_always(path):
        raise OutputFolderError(f"{label}: refusing to write into {path}; choose a folder of its own")
    if path.is_symlink() and not path.exists():
        raise OutputFolderError(f"{label}: {path} is a broken symbolic link")
    if path.exists() and not path.is_dir():
        raise OutputFolderError(f"{label}: {path} is not a directory")
    marker = read_marker(path, label) if path.is_dir() else None
    way_out = "choose a new or empty folder, or add --force to write annsym's files into it (others are left alone)"
    if marker is None and path.is_dir() and not force:
        try:
            names = sorted(p.name for p in path.iterdir() if not _marked_subfolder(p))
        except OSError as exc:
            raise OutputFolderError(f"{label}: cannot read {path}: {exc.strerror or exc}") from exc
        if names:
            raise OutputFolderError(
                f"{label}: {path} is not empty and was not written by annsym (no {MARKER}; it holds "
                f"{_shown(names)}); {way_out}"
            )
    if marker is not None and marker.pid is not None:
        raise OutputFolderError(
            f"{label}: {path} is the staging folder of a run (pid {marker.pid}), not an output folder"
        )
    listed: frozenset[str] = frozenset()
    if marker is not None and kind(marker.command) != kind(command):
        if not force:
            raise OutputFolderError(f"{label}: {path} holds the output of `{kind(marker.command)}`; {way_out}")
    elif marker is not None:
        if identity is not None and marker.identity not in (None, identity) and not force:
            raise OutputFolderError(
                f"{label}: {path} holds another {kind(command)} ({marker.identity}); choose another folder, "
                "or add --force to replace its files"
            )
        listed = frozenset(f for f in marker.files if relative_parts(f) is not None)
        identity = identity if identity is not None else marker.identity
    return OutputFolder(path, command, label, listed, identity)


# --- staging --------------------------------------------------------------------------------


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def clean_stale_staging(folder: Path) -> list[Path]:
    """Remove the staging siblings of ``folder`` (``.NAME.*.partial``) left by killed runs:
    only those marked by annsym with a pid on this host that no longer runs. Returns them."""
    removed = []
    host = socket.gethostname()
    for sibling in sorted(folder.parent.glob(f".{glob.escape(folder.name)}.*{STAGING_SUFFIX}")):
        if sibling.is_symlink() or not sibling.is_dir():
            continue
        try:
            marker = read_marker(sibling)
        except OutputFolderError:
            continue
        if marker is None or marker.pid is None or marker.host != host or _alive(marker.pid):
            continue
        shutil.rmtree(sibling, ignore_errors=True)  # never follows links
        removed.append(sibling)
    return removed


def _staged_files(tmp: Path) -> list[str]:
    """The files a staged run wrote (relative POSIX paths; the staging marker left out)."""
    out = []
    for dirpath, dirnames, filenames in os.walk(tmp):
        here = Path(dirpath)
        rel = here.relative_to(tmp)
        out += [(rel / n).as_posix() for n in filenames if not (here == tmp and n == MARKER)]
        out += [(rel / d).as_posix() for d in dirnames if (here / d).is_symlink()]
    return sorted(out)


def _move_in(folder: OutputFolder, tmp: Path, files: list[str], force: bool) -> None:
    """Move ``files`` from the staging folder ``tmp`` into ``folder`` and delete the stale ones."""
    if not folder.path.exists():
        write_marker(tmp, Marker(folder.command, tuple(files), folder.identity))
        try:
            os.rename(tmp, folder.path)  # a new folder: the whole set appears at once
            return
        except OSError:
            if not folder.path.is_dir():
                raise
        # another run created the folder meanwhile: its rules again
        folder = claim(folder.path, folder.command, force=force, label=folder.label, identity=folder.identity)
    for rel in files:  # every path checked before the marker changes or the first file moves
        folder.check_target(rel)
    folder.begin(files)
    targets = {rel: folder.target(rel) for rel in files}
    for rel, target in targets.items():
        os.replace(tmp / rel, target)
    folder.finish(files)


@contextmanager
def staged(
    path: Path | str,
    command: str,
    *,
    force: bool = False,
    label: str = "output folder",
    identity: str | None = None,
) -> Iterator[Path]:
    """A fresh staging folder to write one run of ``command`` into; when the block ends the
    files are moved into ``path`` (:func:`claim`'s rules; the files of an earlier run that this
    one did not write are deleted, nothing else), so an exception inside the block leaves
    ``path`` untouched and a refused run leaves no empty folder."""
    folder = claim(path, command, force=force, label=label, identity=identity)
    parent = folder.path.parent
    try:
        parent.mkdir(parents=True, exist_ok=True)
        clean_stale_staging(folder.path)
        tmp = Path(tempfile.mkdtemp(prefix=f".{folder.path.name}.", suffix=STAGING_SUFFIX, dir=parent))
        umask = os.umask(0)
        os.umask(umask)
        tmp.chmod(0o777 & ~umask)
        write_marker(tmp, Marker(command, (), identity, os.getpid(), socket.gethostname()))
    except OSError as exc:
        raise OutputFolderError(f"{label}: cannot write to {folder.path}: {exc.strerror or exc}") from exc
    try:
        yield tmp
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    try:
        _move_in(folder, tmp, _staged_files(tmp), force)
    except OSError as exc:
        raise OutputFolderError(f"{label}: cannot write {folder.path}: {exc.strerror or exc}") from exc
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


__all__ = [
    "FORMAT",
    "MARKER",
    "Marker",
    "OutputFolder",
    "OutputFolderError",
    "absolute",
    "claim",
    "clean_stale_staging",
    "inside",
    "kind",
    "out_path",
    "read_marker",
    "relative_parts",
    "staged",
    "warn",
]
