"""A plain ``pip install`` (no extras) runs the README's first steps: the wheel built from
``pyproject.toml``, installed in a fresh venv with its runtime dependencies only (matplotlib
is not among them), runs ``annsym simulate`` and the README's Python example from a folder
outside the checkout; without matplotlib the figures are skipped in one line and the CSV and
the summary are still written.

The venv is built offline: the wheel goes in with ``pip install --no-deps``, and the runtime
dependencies (``Requires-Dist`` of the wheel, followed through their own requirements and
extras) are the ones installed here, made visible to the venv by a ``.pth`` file over a folder
of links to exactly their files. Building the wheel needs the build backend of
``[build-system]`` (pip fetches it from the package index into an isolated build environment).
"""

from __future__ import annotations

import importlib.metadata
import os
import re
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest
from packaging.requirements import Requirement

pytestmark = [pytest.mark.slow, pytest.mark.needs_tool("gcc")]

ROOT = Path(__file__).resolve().parents[2]
#: what the wheel is built from (the checkout's packages, README and pyproject)
SOURCES = ("pyproject.toml", "README.md", "annsym", "codegen", "sim", "study")


def normalise(name: str) -> str:
    """A distribution name in PEP 503 form."""
    return re.sub(r"[-_.]+", "-", name).lower()


def runtime_closure(requires: list[str]) -> list[importlib.metadata.Distribution]:
    """The installed distributions that ``requires`` (Requires-Dist lines, no extra asked for)
    pull in, followed through their requirements and the extras they name."""
    found: dict[str, importlib.metadata.Distribution] = {}
    todo = [(Requirement(r), ()) for r in requires]
    while todo:
        req, extras = todo.pop()
        if req.marker is not None and not any(req.marker.evaluate({"extra": e}) for e in (*extras, "")):
            continue
        key = normalise(req.name)
        if key in found:
            continue
        found[key] = dist = importlib.metadata.distribution(req.name)
        todo += [(Requirement(r), tuple(req.extras)) for r in dist.requires or []]
    return list(found.values())


def link_farm(dists: list[importlib.metadata.Distribution], folder: Path) -> None:
    """Links in ``folder`` to the top-level files and folders of ``dists`` (their packages,
    shared libraries and ``.dist-info``), nothing else of this interpreter's site-packages."""
    folder.mkdir()
    for dist in dists:
        for top in sorted({f.parts[0] for f in dist.files or [] if f.parts[0] != ".."}):
            source = Path(str(dist.locate_file(top)))
            if source.exists() and not (folder / top).exists():
                (folder / top).symlink_to(source)


def build_wheel(tmp: Path) -> Path:
    """The wheel of a copy of the checkout's sources (the build leaves the checkout alone)."""
    src = tmp / "src"
    src.mkdir()
    for name in SOURCES:
        path = ROOT / name
        if path.is_dir():
            shutil.copytree(path, src / name, ignore=shutil.ignore_patterns("__pycache__", "*.egg-info"))
        else:
            shutil.copy2(path, src / name)
    proc = subprocess.run(
        [sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w", str(tmp / "dist"), str(src)],
        capture_output=True,
        text=True,
        check=False,
    )
    if proc.returncode != 0 and re.search(r"No matching distribution|connection|Network", proc.stderr, re.I):
        pytest.skip(f"the build backend could not be fetched: {proc.stderr.strip().splitlines()[-1]}")
    assert proc.returncode == 0, proc.stderr
    (wheel,) = (tmp / "dist").glob("annsym-*.whl")
    return wheel


def wheel_requires(wheel: Path) -> list[str]:
    """The ``Requires-Dist`` lines of ``wheel``'s metadata."""
    with zipfile.ZipFile(wheel) as z:
        meta = next(n for n in z.namelist() if n.endswith(".dist-info/METADATA"))
        text = z.read(meta).decode()
    assert "License-Expression: MIT" in text  # project.license is the SPDX string
    return [line.split(":", 1)[1].strip() for line in text.splitlines() if line.startswith("Requires-Dist:")]


@pytest.fixture(scope="module")
def venv(tmp_path_factory) -> Path:
    """A fresh venv holding the wheel and its runtime dependencies only; returns its bin/."""
    tmp = tmp_path_factory.mktemp("wheel")
    wheel = build_wheel(tmp)
    subprocess.run([sys.executable, "-m", "venv", "--without-pip", str(tmp / "venv")], check=True)
    bin_dir = tmp / "venv" / "bin"
    (site,) = (tmp / "venv" / "lib").glob("python3*/site-packages")
    link_farm(runtime_closure(wheel_requires(wheel)), tmp / "deps")
    (site / "annsym-runtime-deps.pth").write_text(f"{tmp / 'deps'}\n")
    subprocess.run(
        [sys.executable, "-m", "pip", "--python", str(bin_dir / "python"), "install", "-q", "--no-deps", str(wheel)],
        check=True,
        capture_output=True,
    )
    return bin_dir


def run_outside(venv: Path, cwd: Path, *argv: str) -> subprocess.CompletedProcess:
    """``argv`` with the venv first on PATH, from ``cwd`` (outside the checkout), a fresh cache."""
    cwd.mkdir(exist_ok=True)
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV")}
    env |= {"PATH": f"{venv}{os.pathsep}{env.get('PATH', '')}", "ANNSYM_CACHE": str(cwd / "cache")}
    return subprocess.run(list(argv), cwd=cwd, env=env, capture_output=True, text=True, check=False, timeout=300)


def test_the_venv_has_no_matplotlib(venv, tmp_path):
    """The venv imports annsym from the wheel and sees its runtime dependencies, not
    matplotlib (so that the next tests mean something)."""
    code = "import casadi, yourdfpy, annsym; print(annsym.__file__); import matplotlib"
    proc = run_outside(venv, tmp_path / "user", "python", "-c", code)
    assert "No module named 'matplotlib'" in proc.stderr, proc.stderr
    assert Path(proc.stdout.strip()).is_relative_to(venv.parent)


def test_plain_install_simulates_without_figures(venv, tmp_path):
    """``annsym simulate`` from a plain install: exit 0, one line saying the figures were
    skipped and how to get them, the CSV and the summary written, no traceback; ``annsym
    verify`` passes."""
    proc = run_outside(venv, tmp_path / "user", "annsym", "simulate", "--mode", "sampled", "--duration", "1")
    assert proc.returncode == 0, proc.stderr
    assert "Traceback" not in proc.stderr
    assert [ln for ln in proc.stderr.splitlines() if "figures" in ln] == [
        "annsym: figures skipped: install annsym[figures]"
    ]
    out = tmp_path / "user" / "out" / "simulate"
    assert (out / "trajectory.csv").is_file() and (out / "summary.json").is_file()
    assert not list(out.glob("*.png"))
    proc = run_outside(venv, tmp_path / "user", "annsym", "verify", "--samples", "20")
    assert proc.returncode == 0 and "all checks passed" in proc.stdout, proc.stdout + proc.stderr


def test_plain_install_runs_the_readme_python_example(venv, tmp_path):
    """The README's Python example (the ```python block of its "Python API" section) runs in
    the plain install."""
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    section = text.split("\n## Python API\n", 1)[1].split("\n## ", 1)[0]
    (block,) = re.findall(r"```python\n(.*?)```", section, flags=re.S)
    proc = run_outside(venv, tmp_path / "user", "python", "-c", block)
    assert proc.returncode == 0, proc.stderr
    assert "max |e1|" in proc.stdout and "Traceback" not in proc.stderr
