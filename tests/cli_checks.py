"""The check every refused command of the test suite must pass (issue 17): one line, no traceback."""

from __future__ import annotations

import subprocess


def assert_one_error_line(proc: subprocess.CompletedProcess[str], *words: str) -> str:
    """A refused command: non-zero exit, no traceback, exactly one stderr line
    ``annsym: error: ...`` naming ``words``; returns that line."""
    assert proc.returncode != 0, proc.stdout
    assert "Traceback" not in proc.stderr, proc.stderr
    lines = [ln for ln in proc.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1, lines
    assert lines[0].startswith("annsym: error: "), lines[0]
    for word in words:
        assert word in lines[0], (word, lines[0])
    return lines[0]
