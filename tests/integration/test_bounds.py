"""Issue 17, part 2: every setting that sizes work is checked before any work (annsym.budget).

Each row of the issue's table is a regression test: a refused command exits non-zero with
exactly one line on stderr and no traceback, within a timeout and under a 4 GB address-space
limit (the refusal comes from the estimate, never from the allocator); the Python API raises a
ValueError naming the setting. An interrupted study stops within seconds, keeps its finished rows,
leaves no engine process behind, and a rerun resumes.
"""

from __future__ import annotations

import os
import re
import resource
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from annsym import budget
from tests.cli_checks import assert_one_error_line

ROOT = Path(__file__).resolve().parents[2]
#: every refused command must be done within this [s] (its own start-up is about 1–5 s)
TIMEOUT = 60
#: the address-space limit of every command here [bytes]
ADDRESS_SPACE = 4 << 30


def _limit() -> None:
    """In the child: the address-space limit, and SIGINT at its default disposition (a suite run
    in the background of a non-interactive shell inherits SIGINT ignored, and a Python started
    with SIGINT ignored never raises KeyboardInterrupt: Ctrl-C would not reach the study)."""
    resource.setrlimit(resource.RLIMIT_AS, (ADDRESS_SPACE, ADDRESS_SPACE))
    signal.signal(signal.SIGINT, signal.SIG_DFL)


#: one compile cache for the module's commands (the study engine is built once)
CACHE: list[Path] = []


@pytest.fixture(autouse=True, scope="module")
def _cache(tmp_path_factory: pytest.TempPathFactory) -> None:
    CACHE[:] = [tmp_path_factory.mktemp("cache")]


def _env(tmp_path: Path) -> dict[str, str]:
    return dict(os.environ, PYTHONPATH=str(ROOT), ANNSYM_PROGRESS="0", ANNSYM_CACHE=str(CACHE[0]))


def annsym(tmp_path: Path, *argv: str) -> subprocess.CompletedProcess[str]:
    """``annsym ARGV`` in a subprocess, bounded in time and address space."""
    return subprocess.run(
        [sys.executable, "-m", "annsym.cli", *argv],
        cwd=tmp_path,
        env=_env(tmp_path),
        capture_output=True,
        text=True,
        timeout=TIMEOUT,
        preexec_fn=_limit,
        check=False,
    )


SIMULATE = ("simulate", "--robot", "planar2", "--duration", "0.5", "--no-figures")


def test_a_config_rate_of_1e9_is_refused(tmp_path):
    """Row a: ``sample_rate = 1e9`` in --config (was OOM-killed at 23.7 GB)."""
    (tmp_path / "fast.toml").write_text("sample_rate = 1e9\n")
    proc = annsym(tmp_path, *SIMULATE, "--mode", "sampled", "--config", "fast.toml", "--out", "o")
    assert_one_error_line(proc, "sample_rate", "1e+06 Hz")


def test_a_million_hidden_neurons_are_refused(tmp_path):
    """Row b: ``--n-hidden 1000000`` (was std::bad_alloc after 32 s): the estimate and the limit."""
    proc = annsym(tmp_path, *SIMULATE, "--n-hidden", "1000000", "--out", "o")
    assert_one_error_line(proc, "--n-hidden", "GB of memory (estimate)", "--max-memory-gb")


def test_a_rate_far_below_the_stability_limit_is_refused(tmp_path):
    """Row c: ``--rate 1e-3`` (hung past 60 s): below a hundredth of the sampled-stability limit."""
    proc = annsym(tmp_path, *SIMULATE, "--mode", "sampled", "--rate", "1e-3", "--out", "o")
    assert_one_error_line(proc, "--rate", "sampled-stability limit")


def test_a_csv_of_a_million_rows_is_refused_at_once(tmp_path):
    """Row d: a CSV trajectory of 10^6 rows (nothing after 400 s) is refused before it is
    parsed, naming the row limit and how to raise it."""
    rows = 10**6
    lines = "\n".join(f"{k * 1e-5:.6f},{0.3 + 1e-8 * k:.9f},{0.2:.9f}" for k in range(rows))
    (tmp_path / "long.csv").write_text("t,xd_1,xd_2\n" + lines + "\n")
    started = time.perf_counter()
    proc = annsym(tmp_path, *SIMULATE, "--trajectory", "long.csv", "--out", "o")
    assert_one_error_line(proc, "1000000 rows", str(budget.DEFAULT_MAX_TRAJECTORY_ROWS), "ANNSYM_MAX_TRAJECTORY_ROWS")
    assert time.perf_counter() - started < 20


def _set(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "set.toml"
    path.write_text(text)
    return path


def test_a_study_set_rate_of_1e9_is_refused(tmp_path):
    """Row e: ``sample_rate`` values [1e9] in --set (hung, engine orphaned): refused, naming the
    sample, before the engine is built."""
    _set(tmp_path, 'samples = 2\nduration = 0.5\n[keys.sample_rate]\ndist = "choice"\nvalues = [1e9]\n')
    proc = annsym(tmp_path, "study", "--robot", "planar2", "--set", "set.toml", "--no-figures", "--out", "st")
    assert_one_error_line(proc, "sample 0", "sample_rate")


def test_a_study_of_a_billion_samples_is_refused_before_the_draws(tmp_path):
    """Row e (the count): --samples 10^9 is estimated before a sample is drawn."""
    proc = annsym(tmp_path, "study", "--robot", "planar2", "--samples", "1000000000", "--no-figures", "--out", "st")
    assert_one_error_line(proc, "samples", "(estimate)")


@pytest.mark.parametrize("option", ["--config", "--set"])
def test_dev_zero_as_an_input_file_is_one_line(tmp_path, option):
    """Row g: ``--config /dev/zero``, ``--set /dev/zero`` (MemoryError): read with a size limit."""
    command = "simulate" if option == "--config" else "study"
    proc = annsym(tmp_path, command, "--robot", "planar2", option, "/dev/zero", "--out", "o")
    assert_one_error_line(proc, "/dev/zero", "limit")


def test_read_limited_refuses_a_large_file(tmp_path, monkeypatch):
    """Row g: a regular file above its kind's limit is refused by its size, before reading."""
    monkeypatch.setitem(budget.MAX_INPUT_BYTES, "toml", 10)
    path = tmp_path / "big.toml"
    path.write_text("x = 1\n" * 10)
    with pytest.raises(budget.BudgetError, match="above the limit"):
        budget.read_limited(path, "toml")
    (tmp_path / "small.toml").write_text("x = 1\n")
    assert budget.read_limited(tmp_path / "small.toml", "toml") == b"x = 1\n"


def _chain_urdf(n: int) -> str:
    """A serial chain of ``n`` revolute joints (axes z, y, x in turn), 1 kg links."""
    parts = ['<?xml version="1.0"?>', f'<robot name="chain{n}">', '<link name="base"/>']
    prev = "base"
    for i in range(n):
        axis = ("0 0 1", "0 1 0", "1 0 0")[i % 3]
        parts.append(
            f'<joint name="j{i}" type="revolute"><parent link="{prev}"/><child link="l{i}"/>'
            f'<origin xyz="0 0 0.1" rpy="0 0 0"/><axis xyz="{axis}"/>'
            '<limit lower="-2" upper="2" effort="50" velocity="2"/></joint>'
        )
        parts.append(
            f'<link name="l{i}"><inertial><origin xyz="0 0 0.05" rpy="0 0 0"/><mass value="1.0"/>'
            '<inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>'
        )
        prev = f"l{i}"
    return "\n".join([*parts, "</robot>"])


def test_verify_of_a_30_joint_chain_is_refused(tmp_path):
    """Row h: verify of a 30-joint chain (320 s, 6 GB, no warning): estimated and refused."""
    (tmp_path / "chain30.urdf").write_text(_chain_urdf(30))
    proc = annsym(tmp_path, "verify", "--robot", "chain30.urdf")
    assert_one_error_line(proc, "30 joints", "(estimate)", "--max-memory-gb")


def test_the_api_applies_the_same_bounds():
    """The Python API raises a ValueError naming the setting, before any work."""
    import annsym
    from annsym.robots import load_robot

    planar = annsym.Scenario(robot=load_robot("planar2").description)
    for config, setting in (
        (annsym.SimulationConfig(mode="sampled", rate=1e9, duration=0.5), "rate"),
        (annsym.SimulationConfig(mode="sampled", rate=1e-3, duration=0.5), "rate"),
    ):
        with pytest.raises(ValueError, match=rf"^{setting}:"):
            annsym.simulate(planar, config, quiet=True)
    huge = planar.with_params(N_h=10**6)
    with pytest.raises(ValueError, match=r"^N_h:.*estimate"):
        annsym.simulate(huge, annsym.SimulationConfig(duration=0.5), quiet=True)
    with pytest.raises(ValueError, match=r"^N_h:.*estimate"):
        annsym.simulate(planar.with_params(N_h=3000), annsym.SimulationConfig(duration=0.5), quiet=True)
    with pytest.raises(ValueError, match="max_memory_gb"):
        budget.Limits(max_memory_gb=0)
    # a reference faster than the rate can sample (Nyquist): a 1 kHz circle at 1.5 kHz
    fast = annsym.Scenario(robot=planar.robot, trajectory=annsym.Circle(planar.trajectory.centre, 0.01, 1e-3))
    with pytest.raises(ValueError, match=r"^rate:.*Nyquist"):
        annsym.simulate(fast, annsym.SimulationConfig(mode="sampled", rate=1500.0, duration=0.5), quiet=True)


def test_limits_from_the_environment(monkeypatch):
    """ANNSYM_MAX_MEMORY_GB raises the limit; a bad value is one clear error."""
    estimate = budget.build(2, 2, 2, 2000)
    with pytest.raises(budget.BudgetError, match="--max-memory-gb"):
        budget.check(estimate, budget.Limits.from_env(), "this build")
    monkeypatch.setenv("ANNSYM_MAX_MEMORY_GB", "64")
    monkeypatch.setenv("ANNSYM_MAX_HOURS", "100")
    budget.check(estimate, budget.Limits.from_env(), "this build")
    monkeypatch.setenv("ANNSYM_MAX_MEMORY_GB", "lots")
    with pytest.raises(budget.BudgetError, match="ANNSYM_MAX_MEMORY_GB"):
        budget.Limits.from_env()


# --- row f: interrupting a study ------------------------------------------------------------
STUDY = ("study", "--robot", "planar2", "--samples", "1500", "--duration", "2", "--workers", "2", "--no-figures")


def _rows(table: Path) -> int:
    return max(0, sum(1 for _ in table.open()) - 1) if table.is_file() else 0


def _engines(cache: Path) -> list[int]:
    """Pids of the processes running an engine of this test's cache."""
    found = []
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            cmdline = (entry / "cmdline").read_bytes()
        except OSError:
            continue
        if str(cache).encode() in cmdline and b"study_engine" in cmdline:
            found.append(int(entry.name))
    return found


def _start_study(tmp_path: Path) -> tuple[subprocess.Popen[str], Path]:
    """A 1,500-sample study, once it has written its first rows."""
    table = tmp_path / "st" / "study.csv"
    proc = subprocess.Popen(
        [sys.executable, "-m", "annsym.cli", *STUDY, "--out", "st"],
        cwd=tmp_path,
        env=_env(tmp_path),
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        preexec_fn=_limit,
    )
    deadline = time.monotonic() + 240  # the engine's first build included
    while _rows(table) < 4:
        if proc.poll() is not None or time.monotonic() > deadline:
            proc.kill()
            pytest.fail(f"the study did not start: {proc.communicate()[1]}")
        time.sleep(0.1)
    return proc, table


@pytest.mark.parametrize(("sig", "status", "bound"), [(signal.SIGINT, 130, 2.0), (signal.SIGTERM, 143, 5.0)])
def test_an_interrupted_study_stops_at_once_and_resumes(tmp_path, sig, status, bound):
    """Row f: Ctrl-C (SIGINT) stops a 1,500-sample study within 2 s (it took 22 s: queued
    batches ran to the end), SIGTERM within seconds; no engine survives, the finished rows are
    kept and a rerun resumes from them."""
    proc, table = _start_study(tmp_path)
    started = time.monotonic()
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=30)
    elapsed = time.monotonic() - started
    assert proc.returncode == status, err
    assert elapsed < bound, elapsed
    assert "Traceback" not in err
    time.sleep(0.2)  # a killed engine is reaped by the kernel at once; leave it a moment
    assert _engines(CACHE[0]) == []
    kept = _rows(table)
    assert 4 <= kept < 1500
    rerun = subprocess.run(
        [sys.executable, "-m", "annsym.cli", *STUDY, "--samples", str(kept + 2), "--out", "st"],
        cwd=tmp_path,
        env=_env(tmp_path),
        capture_output=True,
        text=True,
        timeout=TIMEOUT,
        preexec_fn=_limit,
        check=False,
    )
    assert rerun.returncode == 0, rerun.stderr
    resumed = re.search(r"\((\d+) already in the table", rerun.stdout)
    assert resumed and int(resumed.group(1)) > 0, rerun.stdout


def test_a_killed_study_leaves_no_engine(tmp_path):
    """Row f: even SIGKILL of the CLI leaves no engine running (they die with their parent)."""
    proc, _ = _start_study(tmp_path)
    proc.kill()
    proc.communicate(timeout=30)
    deadline = time.monotonic() + 5
    while _engines(CACHE[0]) and time.monotonic() < deadline:
        time.sleep(0.1)
    assert _engines(CACHE[0]) == []


# --- rows d and h: progress on the long single steps ----------------------------------------
def test_long_steps_show_progress(tmp_path, monkeypatch, capsys):
    """Rows d and h: the spline of a long CSV trajectory and annsym verify's checks show a
    progress bar (forced on here, as on a terminal)."""
    import numpy as np

    from annsym.trajectory import SPLINE_PROGRESS_STAMPS, SampledTrajectory

    monkeypatch.setenv("ANNSYM_PROGRESS", "1")
    t = np.linspace(0.0, 1.0, SPLINE_PROGRESS_STAMPS)
    SampledTrajectory(t=tuple(t), xd=np.c_[0.3 + 0.01 * t, 0.2 + 0.0 * t]).function()
    assert "trajectory spline" in capsys.readouterr().err
    proc = subprocess.run(
        [sys.executable, "-m", "annsym.cli", "verify", "--robot", "planar2", "--samples", "20"],
        cwd=tmp_path,
        env=_env(tmp_path) | {"ANNSYM_PROGRESS": "1"},
        capture_output=True,
        text=True,
        timeout=TIMEOUT,
        preexec_fn=_limit,
        check=False,
    )
    assert proc.returncode == 0, proc.stderr
    assert "verify planar2" in proc.stderr
