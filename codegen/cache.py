"""Where compiled and generated artefacts are cached: ``$ANNSYM_CACHE`` (default
``~/.cache/annsym``), created on demand.

The cache is bounded: after each new artefact :func:`trim` evicts the least recently used
entries (a file, or a whole generated tree) until the total is within ``$ANNSYM_CACHE_MAX_MB``
megabytes (default :data:`DEFAULT_LIMIT_MB` = 2048; 0: no limit). ``annsym cache --info`` and
``annsym cache --clear`` show and empty it."""

from __future__ import annotations

import hashlib
import importlib
import os
import shutil
from dataclasses import dataclass
from functools import cache
from pathlib import Path


class CacheError(OSError):
    """The cache directory cannot be created or written."""


def cache_root() -> Path:
    """``$ANNSYM_CACHE`` (default ``~/.cache/annsym``); not created."""
    return Path(os.environ.get("ANNSYM_CACHE", Path.home() / ".cache" / "annsym"))


def cache_dir(*parts: str) -> Path:
    """``$ANNSYM_CACHE/<parts...>``, created if missing (raises :class:`CacheError` naming it)."""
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
#: executables, each named by its content hash); the children of every other folder are whole
#: entries (a generated tree, a Cortex-M4 build: used, and evicted, as one).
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


def entries(root: Path | None = None) -> list[Entry]:
    """Every entry of the cache at ``root`` (default :func:`cache_root`), least recently used
    first. Temporary files of a build under way (``*.tmp``, ``tmp*`` folders) are not listed."""
    root = cache_root() if root is None else root
    out: list[Entry] = []
    if not root.is_dir():
        return out
    for dirpath, dirnames, filenames in os.walk(root):
        here = Path(dirpath)
        rel = here.relative_to(root)
        if len(rel.parts) == 1 and rel.parts[0] not in FILE_DIRS:
            for d in dirnames:
                if d.startswith("tmp"):
                    continue
                unit = here / d
                stats = [unit.stat()] + [p.lstat() for p in unit.rglob("*") if p.is_file() and not p.is_symlink()]
                # a unit was last used when any of its files was (or when it was touched)
                out.append(Entry(unit, sum(st.st_size for st in stats[1:]), max(_stat_time(st) for st in stats)))
            dirnames[:] = []
            for name in filenames:  # loose files beside the units are entries of their own
                st = (here / name).lstat()
                out.append(Entry(here / name, st.st_size, _stat_time(st)))
            continue
        dirnames[:] = [d for d in dirnames if not d.startswith("tmp")]
        for name in filenames:
            if name.endswith(".tmp"):
                continue
            p = here / name
            try:
                st = p.lstat()
            except OSError:
                continue
            out.append(Entry(p, st.st_size, _stat_time(st)))
    return sorted(out, key=lambda e: (e.used, str(e.path)))


def touch(path: Path) -> None:
    """Mark ``path`` (an entry) as used now, for the least-recently-used eviction."""
    try:
        os.utime(path)
    except OSError:
        pass


def _remove(path: Path) -> None:
    if path.is_dir() and not path.is_symlink():
        shutil.rmtree(path, ignore_errors=True)
    else:
        path.unlink(missing_ok=True)


def trim(keep: Path | None = None, root: Path | None = None, limit: int | None = -1) -> list[Entry]:
    """Evict the least recently used entries until the cache is within ``limit`` bytes (default
    :func:`limit_bytes`; None: no limit), never ``keep`` (the entry just written). Returns the
    evicted entries."""
    limit = limit_bytes() if limit == -1 else limit
    if limit is None:
        return []
    listed = entries(root)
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
    return evicted


def info(root: Path | None = None) -> dict:
    """Location, number of entries, total size [bytes] and limit [bytes or None] of the cache."""
    root = cache_root() if root is None else root
    listed = entries(root)
    return {"location": str(root), "entries": len(listed), "bytes": sum(e.size for e in listed), "limit": limit_bytes()}


def clear(root: Path | None = None) -> int:
    """Remove every entry of the cache (the folder itself stays); returns the bytes freed."""
    root = cache_root() if root is None else root
    freed = 0
    if not root.is_dir():
        return 0
    for child in root.iterdir():
        freed += sum(p.stat().st_size for p in ([child] if child.is_file() else child.rglob("*")) if p.is_file())
        _remove(child)
    return freed
