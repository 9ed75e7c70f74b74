"""Where compiled and generated artefacts are cached: ``$ANNSYM_CACHE`` (default
``~/.cache/annsym``), created on demand."""

from __future__ import annotations

import hashlib
import importlib
import os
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
