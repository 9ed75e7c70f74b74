"""The README's Python example runs as written (from the repository root)."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


def python_blocks() -> list[str]:
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    return re.findall(r"```python\n(.*?)```", text, flags=re.S)


def test_readme_has_a_python_example():
    """The README shows the Python API with at least one runnable block."""
    assert python_blocks()


@pytest.mark.parametrize("index", range(len(python_blocks())))
def test_readme_python_example_runs(index, monkeypatch, capsys):
    """Each ```python block of the README executes without error and prints something."""
    monkeypatch.chdir(ROOT)
    exec(compile(python_blocks()[index], f"README.md[python {index}]", "exec"), {})  # noqa: S102
    assert capsys.readouterr().out.strip()
