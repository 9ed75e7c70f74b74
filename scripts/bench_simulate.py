"""Wall times of ``annsym simulate`` on the paper's 10 s scenario, as a table.

    python scripts/bench_simulate.py [--runs 5] [--duration 10]

Each row is the whole command as a user types it (Python start-up, imports, the run, the CSV,
the summary and the three figures), median (and min, max) of ``--runs`` warm runs: the
continuous and the sampled Python backend and the C backend (double); then the first, compiling
run of the sampled Python backend in a fresh ``$ANNSYM_CACHE``. Times depend on the machine
and its load (the CPU count and the load average are printed); the CPU column (user + system
time of the command and its worker processes) depends less on the load than the wall time.
"""

from __future__ import annotations

import argparse
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time


def _cpu() -> float:
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def _timed(cmd: list[str], env: dict[str, str]) -> tuple[float, float]:
    """(wall [s], CPU [s] of the command and every process it waited for)."""
    cpu, started = _cpu(), time.perf_counter()
    proc = subprocess.run(cmd, env=env, capture_output=True, text=True, check=False)
    if proc.returncode != 0:
        sys.exit(f"bench_simulate: {' '.join(cmd)} failed:\n{proc.stderr[-2000:]}")
    return time.perf_counter() - started, _cpu() - cpu


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--runs", type=int, default=5, help="warm runs; the median is reported (default 5)")
    p.add_argument("--duration", type=float, default=10.0, help="simulated time [s] (default 10)")
    p.add_argument("--no-cold", action="store_true", help="skip the first, compiling run")
    args = p.parse_args(argv)
    if args.runs < 1 or not args.duration > 0:
        p.error("--runs must be >= 1 and --duration > 0")
    env = dict(os.environ)
    base = [sys.executable, "-m", "annsym.cli", "simulate", "--duration", repr(args.duration)]
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        out = ["--out", f"{tmp}/out"]
        cases = [
            ("python, continuous", [*base, *out]),
            ("python, sampled 4 kHz", [*base, "--mode", "sampled", *out]),
            ("c (double), sampled 4 kHz", [*base, "--mode", "sampled", "--backend", "c", *out]),
        ]
        for label, cmd in cases:
            _timed(cmd, env)  # warm the cache
            runs = [_timed(cmd, env) for _ in range(args.runs)]
            times = [w for w, _ in runs]
            cpu = statistics.median(c for _, c in runs)
            rows.append((label, "warm", statistics.median(times), min(times), max(times), cpu))
        if not args.no_cold:
            cold = dict(env, ANNSYM_CACHE=f"{tmp}/cold-cache")
            t, c = _timed([*base, "--mode", "sampled", *out], cold)
            rows.append(("python, sampled 4 kHz", "first (compiles)", t, t, t, c))
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    print(f"annsym simulate, {args.duration:g} s, CSV + summary + 3 figures; {os.cpu_count()} CPUs, load {load:.2f}")
    print(f"| backend | run | wall, median of {args.runs} [s] | min [s] | max [s] | CPU, median [s] |")
    print("|---|---|---|---|---|---|")
    for label, kind, med, lo, hi, cpu in rows:
        print(f"| {label} | {kind} | {med:.2f} | {lo:.2f} | {hi:.2f} | {cpu:.2f} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
