"""The cache of compiled artefacts is bounded and inspectable: least-recently-used eviction
down to ``ANNSYM_CACHE_MAX_MB``, ``annsym cache --info/--clear``, and one compiled rollout for
every duration (the compiled unit does not depend on the duration). Entries are those the
cache recorded writing (``cache.record``); issue 17's file-safety cases are in
test_file_safety.py."""

from __future__ import annotations

import os

import pytest

from annsym import cli
from codegen import cache


def _entry(path, size, used, unit=None):
    """A file of ``size`` bytes last used at ``used``, recorded as (part of) the entry ``unit``
    (default: the file itself), as the cache's writers record what they write."""
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_bytes(b"x" * size)
    os.utime(path, (used, used))
    cache.record(unit if unit is not None else path)
    return path


@pytest.fixture
def tmp_cache(tmp_path, monkeypatch):
    root = tmp_path / "cache"
    root.mkdir()
    monkeypatch.setenv("ANNSYM_CACHE", str(root))
    monkeypatch.delenv("ANNSYM_CACHE_MAX_MB", raising=False)
    return root


def test_trim_evicts_least_recently_used_first(tmp_cache, monkeypatch):
    """Over the limit, the entries used longest ago go first, the one just written never; a
    generated tree is one entry."""
    old = _entry(tmp_cache / "a.so", 400_000, 1000)
    tree = tmp_cache / "generated" / "abc"
    _entry(tree / "generated_c" / "manifest.json", 300_000, 2000, unit=tree)
    os.utime(tree, (2000, 2000))
    new = _entry(tmp_cache / "c.so", 400_000, 3000)
    monkeypatch.setenv("ANNSYM_CACHE_MAX_MB", str(800_000 / 2**20))
    evicted = cache.trim(keep=new)
    assert [e.path for e in evicted] == [old]
    assert tree.is_dir() and new.is_file()
    monkeypatch.setenv("ANNSYM_CACHE_MAX_MB", str(100_000 / 2**20))
    assert [e.path for e in cache.trim(keep=new)] == [tree]
    assert new.is_file() and not tree.exists()


def test_a_build_folder_is_one_entry(tmp_cache, monkeypatch):
    """A Cortex-M4 build (any folder's child but c-build's) is evicted whole, never file by
    file; the C example's objects in c-build are entries of their own."""
    build = tmp_cache / "embedded" / "cortex-m4-float-speed-abc"
    _entry(build / "firmware.elf", 1000, 1000, unit=build)
    _entry(build / "obj" / "a.o", 1000, 1000, unit=build)
    os.utime(build, (1000, 1000))
    obj = _entry(tmp_cache / "c-build" / "obj" / "host" / "x.o", 500, 500, unit=tmp_cache / "c-build")
    listed = {e.path: e.size for e in cache.entries()}
    assert listed == {build: 2000, obj: 500}
    monkeypatch.setenv("ANNSYM_CACHE_MAX_MB", str(2100 / 2**20))
    assert [e.path for e in cache.trim()] == [obj]
    monkeypatch.setenv("ANNSYM_CACHE_MAX_MB", str(100 / 2**20))
    assert [e.path for e in cache.trim()] == [build] and not build.exists()


def test_touch_protects_a_used_entry(tmp_cache, monkeypatch):
    """Loading an entry (``touch``) makes it the most recently used."""
    a = _entry(tmp_cache / "a.so", 1000, 1000)
    b = _entry(tmp_cache / "b.so", 1000, 2000)
    cache.touch(a)
    monkeypatch.setenv("ANNSYM_CACHE_MAX_MB", str(1500 / 2**20))
    cache.trim()
    assert a.is_file() and not b.exists()


def test_limit_default_zero_and_bad_values(monkeypatch):
    """Default 2048 MB; 0 means no limit; anything else than a number >= 0 is one clear error."""
    monkeypatch.delenv("ANNSYM_CACHE_MAX_MB", raising=False)
    assert cache.limit_bytes() == cache.DEFAULT_LIMIT_MB * 2**20 == 2048 * 2**20
    monkeypatch.setenv("ANNSYM_CACHE_MAX_MB", "0")
    assert cache.limit_bytes() is None
    for bad in ("-1", "lots", "nan", "inf"):
        monkeypatch.setenv("ANNSYM_CACHE_MAX_MB", bad)
        with pytest.raises(cache.CacheError, match="ANNSYM_CACHE_MAX_MB"):
            cache.limit_bytes()


def test_cache_info_and_clear_commands(tmp_cache, capsys):
    """``annsym cache --info`` names the location, entries, size and limit; ``--clear`` empties it."""
    _entry(tmp_cache / "a.so", 2**20, 1000)
    _entry(tmp_cache / "c-build" / "obj" / "x.o", 2**20, 1000, unit=tmp_cache / "c-build")
    assert cli.main(["cache", "--info"]) == 0
    out = capsys.readouterr().out
    assert str(tmp_cache) in out and "entries:  2" in out and "2.0 MB" in out and "2048.0 MB" in out
    assert cli.main(["cache", "--clear"]) == 0
    assert "2 entries, 2.0 MB" in capsys.readouterr().out
    assert tmp_cache.is_dir() and not (tmp_cache / "a.so").exists()
    assert not [p for p in tmp_cache.rglob("*") if p.is_file() and p.name != cache.INDEX]
    assert cli.main(["cache"]) == 0
    assert "entries:  0" in capsys.readouterr().out


def test_one_compiled_rollout_for_every_duration(monkeypatch):
    """The compiled rollout's key does not depend on the duration, short runs included."""
    import sim.simulate as simulate_mod
    from sim.simulate import SimulationConfig, simulate

    specs = []

    class Stop(Exception):
        pass

    def fake_compiled(name, spec, build, quiet=False):
        specs.append(spec)
        raise Stop

    monkeypatch.setattr(simulate_mod, "compiled", fake_compiled)
    for duration in (0.05, 0.3, 1.0, 10.0, 20.0):
        with pytest.raises(Stop):
            simulate(None, SimulationConfig(mode="sampled", duration=duration), quiet=True, warn=False)
    assert all(s == specs[0] for s in specs)
