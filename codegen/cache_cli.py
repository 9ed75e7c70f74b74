"""``annsym cache``: where the compiled artefacts are, how much they take, and emptying it.

The cache (``$ANNSYM_CACHE``, default ``~/.cache/annsym``) holds the compiled rollouts of the
Python simulation, generated trees of non-default scenarios and the C example builds. It is
bounded by ``$ANNSYM_CACHE_MAX_MB`` (default 2048 MB; 0: no limit): least recently used
entries are evicted when a new one is written.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from codegen import cache


def add_arguments(p: argparse.ArgumentParser) -> None:
    g = p.add_mutually_exclusive_group()
    g.add_argument("--info", action="store_true", help="location, entries, total size and limit (the default)")
    g.add_argument(
        "--clear", action="store_true", help="remove every cached artefact (only what the cache recorded writing)"
    )


def _mb(n: int) -> str:
    return f"{n / 2**20:.1f} MB"


def run(args: argparse.Namespace) -> int:
    if args.clear:
        root = cache.cache_root()
        n = len(cache.entries(root))
        freed = cache.clear(root)
        others = cache.unrecorded(root)
        note = f"; left alone, not written by the cache: {', '.join(others[:5])}" + (", ..." if len(others) > 5 else "")
        print(f"cleared {root}: {n} entries, {_mb(freed)}" + (note if others else ""))
        return 0
    data = cache.info()
    limit = "none (ANNSYM_CACHE_MAX_MB=0)" if data["limit"] is None else _mb(data["limit"])
    print(f"location: {data['location']}")
    print(f"entries:  {data['entries']}")
    print(f"size:     {_mb(data['bytes'])}")
    print(f"limit:    {limit} (ANNSYM_CACHE_MAX_MB; least recently used entries are evicted)")
    others = cache.unrecorded(Path(data["location"]))
    if others:
        shown = ", ".join(others[:5]) + (", ..." if len(others) > 5 else "")
        print(f"other:    {len(others)} name(s) the cache did not record writing, never touched: {shown}")
    return 0
