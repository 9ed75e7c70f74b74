"""``annsym bench``: speed, size and memory of ``annsym_step`` on the host.

The scenario options (``--robot``, ``--n-hidden``, …; default the paper's) choose the
generated tree: ``generated_c/`` for the paper's scenario, else the tree
:func:`codegen.host.scenario_tree` generates once into the cache (``--tree`` names one
directly). For each build (default: speed_double, speed_float, size_double, size_float),
compiled with gcc -O2:

- ``ns_per_step``: median over ``--runs`` runs of the mean time per step of ``--steps``
  consecutive ``annsym_step`` calls (CLOCK_MONOTONIC; depends on the machine and its load);
- ``insn_per_step``: mean instructions of one ``annsym_step`` call counted by ``valgrind
  --tool=callgrind`` in the nominal regime of :mod:`codegen.regimes`, every call on its own
  (collection only inside ``annsym_step``, a dump after each call; deterministic for a given
  compiler and libm);
- ``insn_per_step_projecting``: the same in the projecting regime (bounds W_m, V_m so small
  that the projection of (29) acts on the steps counted, α ≠ 1);
- ``insn_worst``: the most instructions one call took in any regime (``regimes``: the mean
  and maximum of each);
- ``text_bytes``: code size of the controller objects (``size``: text);
- ``max_frame_bytes``: the largest stack frame among the controller's functions
  (``-fstack-usage``); ``stack_bytes``: the deepest stack below and including
  ``annsym_step`` from gcc's call graph (``-fcallgraph-info=su``), the C library's frames
  (glibc's ``exp``, ``memcpy``, …: a shared library) not included; the embedded rows count
  them (see :mod:`codegen.bench_embedded`); ``state_bytes``: ``sizeof(annsym_state)``.

Rows are dicts (``target``, ``variant``, ``precision``, ``robot``, ``N_h`` and the figures
above), so other targets (e.g. a Cortex-M4) add rows or columns to the same table; the line
above the table names the robot, N_h and the scenario measured.
"""

from __future__ import annotations

import argparse
import json
import re
import shutil
import statistics
import subprocess
import tempfile
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import jinja2

from annsym import strict_json
from annsym.cli import UserError, add_scenario_arguments, scenario_from_args
from annsym.robots import DEFAULT_ROBOT
from annsym.scenario import Scenario
from codegen.compile import STRICT_FLAGS, compile_object, compiler, link
from codegen.generator import DEFAULT_OUT, TEMPLATES, TREE_BUILDS, c_real
from codegen.host import plant_substeps, scenario_tree, tree_key
from codegen.regimes import REGIMES, Regime, regime_table

#: column key -> heading, in table order
COLUMNS: dict[str, str] = {
    "target": "target",
    "variant": "variant",
    "precision": "precision",
    "ns_per_step": "ns/step (median)",
    "insn_per_step": "insn/step (callgrind)",
    "insn_per_step_projecting": "insn/step projecting",
    "insn_worst": "worst step",
    "text_bytes": "text [B]",
    "max_frame_bytes": "max frame [B]",
    "stack_bytes": "stack [B]",
    "state_bytes": "state [B]",
}
HOST_TARGET = "host x86-64 gcc -O2"
BENCH_FLAGS = (*STRICT_FLAGS, "-O2")
#: targets of the issue, double precision, speed build (reported, not enforced)
TARGET_INSN_PER_STEP = 15000
TARGET_NS_PER_STEP = 2000


def positive_int(text: str) -> int:
    """An argparse type: an integer >= 1 (a count of steps or runs)."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be an integer >= 1, got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be an integer >= 1, got {text!r}")
    return value


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--tree",
        type=Path,
        default=None,
        help=f"generated tree (default: the scenario's; {DEFAULT_OUT.name}/ for the paper's)",
    )
    parser.add_argument(
        "--builds",
        default=",".join(f"{v}_{p}" for v, p in TREE_BUILDS),
        help="comma-separated build directories (default: all of the tree)",
    )
    parser.add_argument("--steps", type=positive_int, default=100_000, help="steps per timed run (default 100000)")
    parser.add_argument("--runs", type=positive_int, default=7, help="timed runs, the median is reported (default 7)")
    parser.add_argument("--no-callgrind", action="store_true", help="skip the instruction count")
    parser.add_argument("--json", type=Path, help="also write the rows to this JSON file")
    parser.add_argument("--no-m4", action="store_true", help="skip the embedded rows (QEMU)")
    add_scenario_arguments(parser, params=False)


#: recorded closed-loop samples replayed by the timed runs (10 s of the tree's scenario at
#: its default rate) and by the callgrind runs
RECORD_SECONDS = 10.0
RECORD_COUNT = 1200


def _driver_source(work: Path, manifest: dict, n_sub: int | None = None) -> Path:
    """The driver of the tree ``manifest`` describes: its scenario's q(0), disturbance gain
    and default rate (its trajectory and plant are the tree's host/ code); ``n_sub`` plant
    RK4 steps per sample (None: :func:`codegen.host.plant_substeps` of the PUMA's plant step)."""
    rate = manifest["defaults"]["sample_rate"]
    scenario = manifest["scenario"]
    env = jinja2.Environment(undefined=jinja2.StrictUndefined, keep_trailing_newline=True, autoescape=False)  # noqa: S701
    template = env.from_string((TEMPLATES / "bench_main.c.j2").read_text())
    text = template.render(
        banner="/* annsym bench driver (codegen/templates/bench_main.c.j2) */",
        nrec=round(RECORD_SECONDS * rate),
        nrec_count=RECORD_COUNT,
        n_sub=plant_substeps(rate) if n_sub is None else n_sub,
        q0=", ".join(c_real(v, "double") for v in scenario["q0"]),
        gain=c_real(scenario["disturbance_gain"], "double"),
    )
    path = work / "bench_main.c"
    path.write_text(text)
    return path


def build_bench(
    tree: Path, build: str, work: Path, manifest: dict, n_sub: int | None = None
) -> tuple[Path, list[Path], list[Path]]:
    """The bench executable of ``build`` of ``tree`` (``manifest``: the tree's; ``n_sub`` as
    :func:`_driver_source`), its controller objects and stack-usage files (``.su``; the
    call-graph files ``.ci`` lie beside them)."""
    ctl, host = tree / build, tree / "host"
    out = work / build
    out.mkdir(parents=True, exist_ok=True)
    flags = (*BENCH_FLAGS, "-fstack-usage", "-fcallgraph-info=su")
    ctl_objs = [compile_object(ctl / name, out, [ctl], flags) for name in ("annsym.c", "annsym_controller_casadi.c")]
    host_objs = [
        compile_object(host / n, work / "host", [host], BENCH_FLAGS)
        for n in ("annsym_plant.c", "annsym_plant_casadi.c")
    ]
    driver_flags = (*BENCH_FLAGS, "-DANNSYM_BENCH_CALLGRIND") if Path(CALLGRIND_HEADER).is_file() else BENCH_FLAGS
    main_obj = compile_object(_driver_source(out, manifest, n_sub), out, [ctl, host], driver_flags)
    exe = link([main_obj, *ctl_objs, *host_objs], out / "bench", ("-O2",))
    # -fstack-usage names its file after the object being written (compile_object's temporary)
    return exe, ctl_objs, sorted(p for obj in ctl_objs for p in obj.parent.glob(f"{obj.stem}*.su"))


def time_per_step(exe: Path, steps: int, runs: int) -> tuple[float, list[float]]:
    """Median ns per step over ``runs`` runs, and every run. A driver whose recorded closed
    loop fails (the scenario's loop diverges) is a :class:`UserError` saying so."""
    proc = subprocess.run([str(exe), "time", str(steps), str(runs)], capture_output=True, text=True, check=False)
    if proc.returncode != 0:
        said = proc.stderr.strip().splitlines()[-1] if proc.stderr.strip() else f"exit status {proc.returncode}"
        raise UserError(
            f"bench: {said}; the run it times is the scenario's own (annsym simulate --mode sampled with the "
            "same options shows where it fails)"
        )
    values = [float(x) for x in proc.stdout.split()]
    return statistics.median(values), values


#: valgrind's client requests: the driver dumps the counts of each step (callgrind only)
CALLGRIND_HEADER = "/usr/include/valgrind/callgrind.h"


def step_counts(exe: Path, regime: Regime, steps: int = RECORD_COUNT) -> list[int]:
    """Instructions of each of ``steps`` ``annsym_step`` calls of the driver ``exe`` in
    ``regime``, counted by callgrind with collection switched on inside ``annsym_step`` only
    and a dump after every call (the driver's ``count`` mode). The recording's calls come
    before the first dump, which is dropped, and the program's exit adds a last, empty one."""
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "cg.out"
        proc = subprocess.run(
            [
                *("valgrind", "--tool=callgrind", f"--callgrind-out-file={out}", "--combine-dumps=yes"),
                *("--collect-atstart=no", "--toggle-collect=annsym_step"),
                *(str(exe), "count", str(steps + 1), *regime.driver_args()),
            ],
            capture_output=True,
            text=True,
            check=False,
        )
        if proc.returncode != 0:
            raise RuntimeError(f"the bench driver failed under callgrind:\n{proc.stderr[-2000:]}")
        totals = [int(m) for m in re.findall(r"^totals:\s*(\d+)", out.read_text(), flags=re.MULTILINE)]
    counts = totals[1 : steps + 1]
    if len(counts) != steps:
        raise RuntimeError(f"callgrind dumped {len(totals)} counts for {steps + 1} steps (driver without dumps?)")
    return counts


def regime_counts(exe: Path, steps: int = RECORD_COUNT) -> dict[str, dict[str, int]]:
    """Mean, minimum and maximum instructions per call in each regime of :data:`REGIMES`."""
    out = {}
    for regime in REGIMES:
        c = step_counts(exe, regime, steps)
        out[regime.name] = {"mean": round(statistics.fmean(c)), "min": min(c), "max": max(c), "steps": len(c)}
    return out


def text_bytes(objects: Sequence[Path]) -> int:
    proc = subprocess.run(["size", *map(str, objects)], capture_output=True, text=True, check=True)
    return sum(int(line.split()[0]) for line in proc.stdout.splitlines()[1:])


def max_frame(su_files: Sequence[Path]) -> int:
    """Largest frame of a function in the ``.su`` files of -fstack-usage."""
    frames = []
    for su in su_files:
        if su.is_file():
            frames += [int(line.split("\t")[1]) for line in su.read_text().splitlines() if "\t" in line]
    return max(frames, default=0)


def stack_depth(su_files: Sequence[Path]) -> int:
    """Deepest stack [bytes] below ``annsym_step`` from the ``.ci`` files beside ``su_files``
    (functions outside the controller counted as 0)."""
    from codegen.embedded.toolchain import CallGraph

    graph = CallGraph.read(sorted(su.with_suffix(".ci") for su in su_files if su.with_suffix(".ci").is_file()))
    return graph.worst_stack("annsym_step")[0] if "annsym_step" in graph.frames else 0


def host_rows(
    tree: Path,
    builds: Sequence[str],
    steps: int,
    runs: int,
    callgrind: bool = True,
    work: Path | None = None,
    n_sub: int | None = None,
) -> list[dict[str, Any]]:
    """One row per build with the host figures (see the module docstring; ``n_sub`` as
    :func:`_driver_source`)."""
    manifest = json.loads((tree / "manifest.json").read_text())
    info = {b["name"]: b for b in manifest["builds"]}
    from codegen.progress import progress

    rows = []
    with tempfile.TemporaryDirectory() as tmp, progress(len(builds), "bench", "build") as bar:
        base = Path(work) if work is not None else Path(tmp)
        for build in builds:
            bar.set_postfix_str(build)
            exe, objs, sus = build_bench(tree, build, base, manifest, n_sub)
            median, _ = time_per_step(exe, steps, runs)
            row: dict[str, Any] = {
                "target": HOST_TARGET if compiler() == "gcc" else f"host {compiler()} -O2",
                "variant": info[build]["variant"],
                "precision": info[build]["precision"],
                "robot": manifest["robot"]["name"],
                "N_h": manifest["sizes"]["N_h"],
                "ns_per_step": round(median, 1),
                "insn_per_step": None,
                "insn_per_step_projecting": None,
                "insn_worst": None,
                "text_bytes": text_bytes(objs),
                "max_frame_bytes": max_frame(sus),
                "stack_bytes": stack_depth(sus),
                "state_bytes": info[build]["memory"]["state"],
            }
            if callgrind and shutil.which("valgrind"):
                row["regimes"] = regime_counts(exe)
                row["insn_per_step"] = row["regimes"]["nominal"]["mean"]
                row["insn_per_step_projecting"] = row["regimes"]["projecting"]["mean"]
                row["insn_worst"] = max(r["max"] for r in row["regimes"].values())
            rows.append(row)
            bar.update(1)
    return rows


def format_table(rows: Sequence[dict[str, Any]], columns: dict[str, str] = COLUMNS) -> str:
    """Plain-text table of ``rows`` (missing entries shown as "–")."""
    keys = [k for k in columns if any(k in r for r in rows)]
    cells = [[columns[k] for k in keys]]
    cells += [["–" if r.get(k) is None else str(r[k]) for k in keys] for r in rows]
    widths = [max(len(row[i]) for row in cells) for i in range(len(keys))]
    lines = [
        "  ".join(c.rjust(w) if i > 2 else c.ljust(w) for i, (c, w) in enumerate(zip(row, widths, strict=True)))
        for row in cells
    ]
    lines.insert(1, "  ".join("-" * w for w in widths))
    return "\n".join(lines)


def measured_line(manifest: dict) -> str:
    """What the table measured: robot, sizes, N_h and the scenario of the tree."""
    sz = manifest["sizes"]
    return (
        f"robot {manifest['robot']['name']} (n = {sz['n']}, m = {sz['m']}, p = {sz['p']}), N_h = {sz['N_h']}; "
        f"scenario: {manifest['scenario']['description']}; {manifest['defaults']['sample_rate']:g} Hz"
    )


def scenario_and_tree(args: argparse.Namespace) -> tuple[object, Path]:
    """The scenario of the options and the tree to measure: ``--tree``, else the scenario's.
    A ``--tree`` generated for another robot or N_h than ``--robot``/``--n-hidden`` name is
    refused."""
    scenario = scenario_from_args(args)
    if args.tree is None:
        return scenario, scenario_tree(scenario)  # type: ignore[arg-type]
    manifest_path = Path(args.tree) / "manifest.json"
    if not manifest_path.is_file():
        raise UserError(f"--tree: {args.tree} holds no generated tree (manifest.json missing)")
    manifest = json.loads(manifest_path.read_text())
    named = scenario.robot != DEFAULT_ROBOT or args.n_hidden is not None  # type: ignore[attr-defined]
    have = (manifest["robot"]["name"], manifest["sizes"]["N_h"])
    want = (scenario.robot.name, scenario.n_hidden)  # type: ignore[attr-defined]
    if named and have != want:
        raise UserError(
            f"--tree: {args.tree} is generated for {have[0]} with N_h = {have[1]}, not {want[0]} with N_h = {want[1]}"
        )
    return scenario, Path(args.tree)


def run(args: argparse.Namespace) -> int:
    builds = [b.strip() for b in args.builds.split(",") if b.strip()]
    scenario, tree = scenario_and_tree(args)
    manifest = json.loads((tree / "manifest.json").read_text())
    n_sub = plant_substeps(manifest["defaults"]["sample_rate"], scenario)  # type: ignore[arg-type]
    rows = host_rows(tree, builds, args.steps, args.runs, callgrind=not args.no_callgrind, n_sub=n_sub)
    columns = dict(COLUMNS)
    note = ""
    if not args.no_m4:
        from codegen import bench_embedded

        for target, precision, variants in bench_embedded.BENCH_BUILDS:
            try:
                rows += bench_embedded.embedded_rows(variants, precision, scenario=scenario, target=target)
                columns |= bench_embedded.COLUMNS
            except Exception as exc:  # missing cross tools: report and go on
                note += f"\n{target} {precision} rows skipped: {exc}"
    print(measured_line(manifest))
    print(format_table(rows, columns))
    if any(r.get("regimes") for r in rows):
        print()
        print(regime_table(rows))
    targets = ""
    if tree_key(scenario) == tree_key(Scenario()):  # type: ignore[arg-type]
        targets = f"; target for speed/double: <= {TARGET_INSN_PER_STEP} insn and <= {TARGET_NS_PER_STEP} ns per step"
    print(
        f"\nsteps per timed run: {args.steps}, runs: {args.runs}{targets}; host stack: the C library's frames "
        "not included; MCU rate: 1 instruction per cycle assumed (an estimate)" + note
    )
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        strict_json.write(args.json, rows, sort_keys=False)
    return 0


__all__ = [
    "COLUMNS",
    "add_arguments",
    "format_table",
    "host_rows",
    "measured_line",
    "positive_int",
    "regime_counts",
    "run",
]
