"""Wall times of the user's workflow for one robot, as a table (median of several warm runs).

    python scripts/bench_workflow.py --robot FILE.urdf --tip LINK [--runs 5] [--duration 10]

Rows: ``annsym generate`` (cold), ``annsym build --target cortex-m4`` (cold cache), the first
``annsym simulate --mode sampled`` (compiles the rollout), the same warm (median of ``--runs``;
CSV, summary and the three figures included), and the C backend warm. Each cold row runs with a
fresh ``$ANNSYM_CACHE``; the warm rows reuse it. Times depend on the machine and its load.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path


def _timed(cmd: list[str], env: dict[str, str]) -> float:
    started = time.perf_counter()
    proc = subprocess.run(cmd, env=env, capture_output=True, text=True, check=False)
    if proc.returncode != 0:
        sys.exit(f"bench_workflow: {' '.join(cmd)} failed:\n{proc.stderr[-2000:]}")
    return time.perf_counter() - started


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--robot", default="puma560")
    p.add_argument("--tip", default=None)
    p.add_argument("--runs", type=int, default=5, help="warm runs; the median is reported (default 5)")
    p.add_argument("--duration", type=float, default=10.0, help="simulated time [s] (default 10)")
    args = p.parse_args(argv)
    if args.runs < 1 or not args.duration > 0:
        p.error("--runs must be >= 1 and --duration > 0")
    robot = ["--robot", args.robot] + (["--tip", args.tip] if args.tip else [])
    annsym = [sys.executable, "-m", "annsym.cli"]
    rows: list[tuple[str, str]] = []
    with tempfile.TemporaryDirectory() as tmp:
        env = os.environ | {"ANNSYM_CACHE": str(Path(tmp) / "cache")}
        out = Path(tmp) / "out"
        rows.append(("generate (cold)", f"{_timed([*annsym, 'generate', *robot, '--out', str(out / 'g')], env):.1f}"))
        build = [*annsym, "build", *robot, "--target", "cortex-m4", "--out", str(out / "m4")]
        rows.append(("build cortex-m4 speed/float (cold)", f"{_timed(build, env):.1f}"))
        sim = [*annsym, "simulate", *robot, "--mode", "sampled", "--duration", str(args.duration), "--quiet"]
        rows.append(
            (f"simulate {args.duration:g} s, first (compiles)", f"{_timed([*sim, '--out', str(out / 's')], env):.1f}")
        )
        warm = [_timed([*sim, "--out", str(out / "s")], env) for _ in range(args.runs)]
        rows.append((f"simulate {args.duration:g} s, warm (median of {args.runs})", f"{statistics.median(warm):.2f}"))
        _timed([*sim, "--backend", "c", "--out", str(out / "c")], env)  # builds the example once
        warm_c = [_timed([*sim, "--backend", "c", "--out", str(out / "c")], env) for _ in range(args.runs)]
        rows.append(
            (
                f"simulate --backend c {args.duration:g} s, warm (median of {args.runs})",
                f"{statistics.median(warm_c):.2f}",
            )
        )
    width = max(len(r[0]) for r in rows)
    print(f"robot {args.robot}" + (f", tip {args.tip}" if args.tip else ""))
    print(f"{'step':<{width}}  wall [s]")
    print(f"{'-' * width}  --------")
    for name, value in rows:
        print(f"{name:<{width}}  {value:>8}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
