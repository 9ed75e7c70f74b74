"""Where compiled and generated artefacts are cached: ``$ANNSYM_CACHE`` (an absolute path;
default ``~/.cache/annsym``), created on demand.

The cache is bounded: after each new artefact :func:`trim` evicts the least recently used
entries (a file, or a whole generated tree) until the total is within ``$ANNSYM_CACHE_MAX_MB``
megabytes (default :data:`DEFAULT_LIMIT_MB` = 2048; 0: no limit). ``annsym cache --info`` and
``annsym cache --clear`` show and empty it.

The cache touches only what it wrote: every entry is recorded in the index :data:`INDEX` at
the root when it is written (:func:`record`), and eviction and ``--clear`` remove listed entries
only (each a plain relative path inside the root, no link on its way), never another file of
that folder. An empty or relative ``$ANNSYM_CACHE`` is an error, never the working folder."""

from __future__ import annotations

import fcntl
import hashlib
import importlib
import os
import shutil
import stat
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from functools import cache
from pathlib import Path

from codegen.outdir import inside, relative_parts

#: The index of the cache's entries at its root: a header line, then one relative path a line.
INDEX = ".annsym-cache"
#: The index's first line (its format version).
INDEX_HEADER = "annsym-cache 1"


class CacheError(OSError):
    """The cache directory cannot be created or written, or ``$ANNSYM_CACHE`` is not usable."""


def cache_root() -> Path:
    """``$ANNSYM_CACHE`` (default ``~/.cache/annsym``); not created. An empty or relative value
    raises :class:`CacheError` (it would be the working folder, or depend on it)."""
    raw = os.environ.get("ANNSYM_CACHE")
    if raw is None:
        return Path.home() / ".cache" / "annsym"
    if raw.strip() == "":
        raise CacheError("ANNSYM_CACHE: is empty; set it to an absolute folder, or unset it (default ~/.cache/annsym)")
    path = Path(raw).expanduser()
    if not path.is_absolute():
        raise CacheError(f"ANNSYM_CACHE: must be an absolute path, got {raw!r}")
    return path


def cache_dir(*parts: str) -> Path:
    """``$ANNSYM_CACHE/<parts...>``, created if missing (raises :class:`CacheError` naming it).
    The cache's size limit (:func:`limit_bytes`) is checked first, so that a bad
    ``$ANNSYM_CACHE_MAX_MB`` is refused before any work, whether the artefact is cached or not."""
    limit_bytes()
    path = cache_root().joinpath(*parts)
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise CacheError(f"ANNSYM_CACHE: cannot create {path}: {exc.strerror or exc}") from exc
    return path


@cache
def source_digest(*packages: str) -> str:
    """SHA-256 over the files of ``packages`` (Python sources, templates, C), sorted by path:
    what a cached artefact built from them depends on besides its own inputs."""
    h = hashlib.sha256()
    for name in packages:
        root = Path(importlib.import_module(name).__file__).parent  # type: ignore[arg-type]
        for path in sorted(root.rglob("*")):
            if path.is_file() and path.suffix in (".py", ".j2", ".c", ".h", ".ld"):
                h.update(f"{name}/{path.relative_to(root)}".encode())
                h.update(path.read_bytes())
    return h.hexdigest()


#: Default size limit of the cache [MB]; ``$ANNSYM_CACHE_MAX_MB`` overrides it (0: no limit).
DEFAULT_LIMIT_MB = 2048

#: Folders of the cache whose files are entries of their own (the C example's objects and
#: executables, each named by its content hash); every other recorded folder is one entry (a
#: generated tree, a Cortex-M4 build: used, and evicted, as one).
FILE_DIRS = ("c-build",)


def limit_bytes() -> int | None:
    """The cache's size limit in bytes: ``$ANNSYM_CACHE_MAX_MB`` megabytes (default
    :data:`DEFAULT_LIMIT_MB`; ``0``: unlimited, None is returned)."""
    raw = os.environ.get("ANNSYM_CACHE_MAX_MB")
    if raw is None or raw.strip() == "":
        return DEFAULT_LIMIT_MB * 2**20
    try:
        mb = float(raw)
    except ValueError:
        mb = -1.0
    if not (mb >= 0 and mb != float("inf")):
        raise CacheError(f"ANNSYM_CACHE_MAX_MB: must be a number of megabytes >= 0 (0: no limit), got {raw!r}")
    return None if mb == 0 else int(mb * 2**20)


@dataclass(frozen=True)
class Entry:
    """One evictable unit of the cache: a file, or a whole generated tree. ``size`` [bytes],
    ``used``: last use (POSIX time [s]: the later of access and modification time; the cache
    touches an entry when it loads it)."""

    path: Path
    size: int
    used: float


def _stat_time(st: os.stat_result) -> float:
    return max(st.st_atime, st.st_mtime)


@contextmanager
def _locked_index(root: Path) -> Iterator[Path]:
    """The index of the cache at ``root``, created if missing, locked (``flock``) while the
    block runs, so that concurrent runs never lose each other's records."""
    index = root / INDEX
    if index.is_symlink():
        raise CacheError(f"ANNSYM_CACHE: {index} is a symbolic link; remove it")
    fd = os.open(index, os.O_RDWR | os.O_CREAT | os.O_NOFOLLOW, 0o644)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX)
        if os.fstat(fd).st_size == 0:
            os.write(fd, (INDEX_HEADER + "\n").encode())
        yield index
    finally:
        os.close(fd)  # releases the lock


def _read_index(index: Path) -> list[str]:
    """The recorded entries (relative paths, first record first, each once); an index of another
    format lists none."""
    try:
        lines = index.read_text().splitlines()
    except (OSError, UnicodeDecodeError):
        return []
    if not lines or lines[0] != INDEX_HEADER:
        return []
    return list(dict.fromkeys(ln for ln in lines[1:] if relative_parts(ln) is not None))


def _write_index(index: Path, rels: list[str]) -> None:
    """Rewrite the (locked) index in place with ``rels``."""
    with open(index, "r+") as fh:
        fh.write("".join(f"{line}\n" for line in [INDEX_HEADER, *rels]))
        fh.truncate()


def record(path: Path, root: Path | None = None) -> None:
    """Record ``path`` (a file or folder the cache just wrote, below ``root``: default
    :func:`cache_root`) as an entry: only recorded entries are ever evicted or cleared."""
    root = cache_root() if root is None else root
    try:
        rel = Path(path).relative_to(root).as_posix()
    except ValueError as exc:
        raise ValueError(f"{path} is not inside the cache {root}") from exc
    if relative_parts(rel) is None:
        raise ValueError(f"{path} is not an entry of the cache {root}")
    with _locked_index(root) as index:
        if rel not in _read_index(index):
            with open(index, "a") as fh:
                fh.write(rel + "\n")


def _unit(path: Path) -> Entry | None:
    """A recorded folder as one entry (its files' sizes; last used: its latest time)."""
    stats = [path.stat()]
    size = 0
    for dirpath, _, filenames in os.walk(path):
        for name in filenames:
            st = (Path(dirpath) / name).lstat()
            if stat.S_ISREG(st.st_mode):
                size += st.st_size
                stats.append(st)
    return Entry(path, size, max(_stat_time(st) for st in stats))


def _files(path: Path) -> Iterator[Entry]:
    """The files of a recorded folder of :data:`FILE_DIRS`, each an entry (temporary files of
    a build under way, ``*.tmp*``, left out)."""
    for dirpath, dirnames, filenames in os.walk(path):
        dirnames[:] = [d for d in dirnames if not d.startswith("tmp")]
        for name in filenames:
            p = Path(dirpath) / name
            if ".tmp" in name:
                continue
            try:
                st = p.lstat()
            except OSError:
                continue
            if stat.S_ISREG(st.st_mode):
                yield Entry(p, st.st_size, _stat_time(st))


def _listed_entries(root: Path, rels: list[str]) -> list[Entry]:
    out: list[Entry] = []
    for rel in rels:
        path = inside(root, rel)
        if path is None:
            continue
        try:
            st = path.lstat()
        except OSError:
            continue
        if stat.S_ISDIR(st.st_mode):
            if rel in FILE_DIRS:
                out.extend(_files(path))
            else:
                out.append(_unit(path))
        elif stat.S_ISREG(st.st_mode):
            out.append(Entry(path, st.st_size, _stat_time(st)))
    return sorted(out, key=lambda e: (e.used, str(e.path)))


def entries(root: Path | None = None) -> list[Entry]:
    """Every recorded entry of the cache at ``root`` (default :func:`cache_root`) that is still
    there, least recently used first. Nothing else in the folder is listed."""
    root = cache_root() if root is None else root
    if not (root / INDEX).is_file():
        return []
    return _listed_entries(root, _read_index(root / INDEX))


def touch(path: Path) -> None:
    """Mark ``path`` (an entry) as used now, for the least-recently-used eviction."""
    try:
        os.utime(path)
    except OSError:
        pass


def _remove(path: Path) -> None:
    """Remove an entry (a folder: with every file in it; links are removed, never followed)."""
    if path.is_dir() and not path.is_symlink():
        shutil.rmtree(path, ignore_errors=True)
    else:
        path.unlink(missing_ok=True)


def _compact(index: Path, root: Path) -> None:
    """Drop the records of entries that are gone from the (locked) index."""
    rels = _read_index(index)
    _write_index(index, [r for r in rels if (p := inside(root, r)) is not None and (p.exists() or p.is_symlink())])


def trim(keep: Path | None = None, root: Path | None = None, limit: int | None = -1) -> list[Entry]:
    """Record ``keep`` (the entry just written; never evicted), then evict the least recently
    used recorded entries until the cache is within ``limit`` bytes (default
    :func:`limit_bytes`; None: no limit). Returns the evicted entries."""
    root = cache_root() if root is None else root
    if keep is not None:
        record(keep, root)
    limit = limit_bytes() if limit == -1 else limit
    if limit is None:
        return []
    with _locked_index(root) as index:
        listed = _listed_entries(root, _read_index(index))
        total = sum(e.size for e in listed)
        evicted = []
        for e in listed:
            if total <= limit:
                break
            if keep is not None and (e.path == keep or keep in e.path.parents):
                continue
            _remove(e.path)
            total -= e.size
            evicted.append(e)
        if evicted:
            _compact(index, root)
    return evicted


def info(root: Path | None = None) -> dict:
    """Location, number of entries, total size [bytes] and limit [bytes or None] of the cache."""
    root = cache_root() if root is None else root
    listed = entries(root)
    return {"location": str(root), "entries": len(listed), "bytes": sum(e.size for e in listed), "limit": limit_bytes()}


def clear(root: Path | None = None) -> int:
    """Remove every recorded entry of the cache (the folder, its index and every file the cache
    did not write stay); returns the bytes freed."""
    root = cache_root() if root is None else root
    if not (root / INDEX).is_file():
        return 0
    with _locked_index(root) as index:
        listed = _listed_entries(root, _read_index(index))
        for e in listed:
            _remove(e.path)
        _compact(index, root)
    return sum(e.size for e in listed)


def unrecorded(root: Path | None = None) -> list[str]:
    """The names at the top of the cache folder that hold nothing the cache recorded (files
    of the user's, say): never touched by :func:`trim` or :func:`clear`."""
    root = cache_root() if root is None else root
    if not root.is_dir():
        return []
    tops = {rel.split("/", 1)[0] for rel in (_read_index(root / INDEX) if (root / INDEX).is_file() else [])}
    return sorted(p.name for p in root.iterdir() if p.name != INDEX and p.name not in tops)
