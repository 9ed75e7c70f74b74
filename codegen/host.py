"""The generated C closed loop on the host: build the example, run it, read its CSV.

:func:`run_closed_loop_c` is the C backend of ``annsym simulate --backend c``. The paper's
scenario runs the committed ``generated_c/``; any other scenario a tree generated for it once
and cached by content hash (:func:`scenario_tree`), and the example binary is cached beside it.
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import tempfile
from pathlib import Path

import numpy as np

from annsym import closed_loop
from annsym.params import ControllerParams
from annsym.scenario import Scenario
from codegen import outdir
from codegen.cache import CacheError, cache_dir, record, source_digest, touch, trim
from codegen.compile import OPT_FLAGS, STRICT_FLAGS, build_example
from codegen.generator import DEFAULT_OUT, generate_tree
from codegen.progress import run_counting_lines


class ClosedLoopCError(RuntimeError):
    """The C example failed. ``columns`` and ``rows`` hold what it printed before (a
    controller error stops the run: exit status 3), ``stderr`` its message."""

    def __init__(self, message: str, columns: list[str], rows: np.ndarray, returncode: int, stderr: str) -> None:
        super().__init__(message)
        self.columns, self.rows, self.returncode, self.stderr = columns, rows, returncode, stderr


def params_file_text(params: ControllerParams, scenario: Scenario | None = None) -> str:
    """The ``--params`` file of the example: every runtime parameter, φ̂(0) and, unless
    zero, the initial weights W0, V0 (column-major), one ``name v1 v2 …`` line each, for the
    robot of ``scenario`` (None: the paper's)."""
    scenario = scenario if scenario is not None else Scenario()
    if params != scenario.params:
        scenario = scenario.with_values(params=params)
    desc = scenario.robot
    vec = scenario.runtime_vectors()
    init = params.initial_state(desc)
    lines = [f"{k} " + " ".join(repr(float(x)) for x in np.ravel(v)) for k, v in vec.items()]
    lines.append("phi0 " + " ".join(repr(float(x)) for x in init["phi_hat"]))
    for name, key in (("W0", "W"), ("V0", "V")):
        M = np.asarray(init[key])
        if np.any(M != 0):
            lines.append(f"{name} " + " ".join(repr(float(x)) for x in np.ravel(M, order="F")))
    return "\n".join(lines) + "\n"


def sensing_file_text(scenario: Scenario, Ts: float) -> str:
    """The ``sense_*`` lines of the ``--params`` file: the scenario's sensing model
    (:mod:`annsym.sensing`) at the sample period ``Ts`` [s]; empty with ideal sensors. The
    values are the Python loop's (:meth:`annsym.sensing.SensingModel.runtime_vector`)."""
    sensing = scenario.sensing
    lines = []
    if sensing.quantize:
        n, values = scenario.robot.n, sensing.runtime_vector(scenario.robot, Ts)
        lines.append("sense_resolution " + " ".join(repr(float(v)) for v in values[:n]))
        lines.append(f"sense_offset {float(values[n])!r}")
    if sensing.filter:
        alpha, beta = sensing.filter_coefficients(Ts)
        lines += [f"sense_alpha {alpha!r}", f"sense_beta {beta!r}"]
    if sensing.delay:
        lines.append("sense_delay 1")
    return "".join(line + "\n" for line in lines)


def write_noise_file(scenario: Scenario, path: Path, n_samples: int) -> None:
    """The camera noise of ``n_samples`` samples for ``--noise``: native doubles, sample by sample
    (the draws of :meth:`annsym.sensing.SensingModel.noise_samples`, as the Python loop's)."""
    noise = scenario.sensing.noise_samples(n_samples, scenario.robot.m)
    np.ascontiguousarray(noise, dtype=np.float64).tofile(path)


def plant_substeps(rate: float, scenario: Scenario | None = None) -> int:
    """RK4 plant steps per sample at ``rate`` [Hz] for ``scenario`` (None: the paper's):
    :func:`annsym.closed_loop.scenario_substeps`, the plant step bounded by the friction's
    stiffness as in the Python simulation."""
    return closed_loop.scenario_substeps(scenario if scenario is not None else Scenario(), 1.0 / rate)


def tree_key(scenario: Scenario) -> dict:
    """What a generated tree depends on: the scenario's structure and q(0) (the runtime
    parameters and the disturbance gain reach the example on its command line)."""
    return scenario.structure() | {"q0": list(scenario.q0)}


def _remove_tree(tree: Path) -> None:
    """Remove an unfinished generated tree of the cache (no manifest) before its replacement:
    only one annsym marked (:mod:`codegen.outdir`); any other folder there raises CacheError."""
    if not (tree.exists() or tree.is_symlink()):
        return
    if tree.is_symlink() or not tree.is_dir() or outdir.read_marker(tree) is None:
        raise CacheError(f"ANNSYM_CACHE: {tree} is not a tree annsym generated; remove it")
    shutil.rmtree(tree, ignore_errors=True)


def tree_scenario(scenario: Scenario) -> Scenario:
    """The scenario a cached tree of ``scenario`` is generated for: its structure and q(0), the
    robot's default parameters with its N_h (:meth:`Scenario.with_default_params`: derived
    defaults included, never the paper's gains on another arm) and disturbance gain 1."""
    return scenario.with_default_params().with_values(disturbance_gain=1.0)


def scenario_tree(scenario: Scenario) -> Path:
    """The generated tree of ``scenario``: the committed ``generated_c/`` when the scenario
    has its structure, else a tree generated once into ``$ANNSYM_CACHE/generated/<hash>``
    (content hash of :func:`tree_key` and the generator's sources)."""
    if tree_key(scenario) == tree_key(Scenario()) and (DEFAULT_OUT / "manifest.json").is_file():
        return DEFAULT_OUT
    blob = json.dumps(tree_key(scenario), sort_keys=True) + source_digest("annsym", "codegen")
    root = cache_dir("generated", hashlib.sha256(blob.encode()).hexdigest()[:24])
    tree = root / "generated_c"
    if not (tree / "manifest.json").is_file():
        with tempfile.TemporaryDirectory(dir=root) as tmp:
            partial = Path(tmp) / "generated_c"
            # the robot's default parameters (derived ones included) and disturbance gain 1: the
            # runtime values reach the example on its command line, so one tree serves every
            # value of them
            generate_tree(partial, scenario=tree_scenario(scenario))
            _remove_tree(tree)
            os.replace(partial, tree)  # atomic: a concurrent run never sees half a tree
        trim(keep=root)
    else:
        touch(root)
    return tree


def run_closed_loop_c(
    duration: float,
    rate: float,
    precision: str,
    workdir: Path,
    log_period: float = 1e-3,
    params: ControllerParams | None = None,
    *,
    variant: str = "speed",
    n_sub: int | None = None,
    disturbance_gain: float | None = None,
    source: Path | None = None,
    scenario: Scenario | None = None,
    quiet: bool = False,
) -> tuple[list[str], np.ndarray]:
    """Run the closed loop of ``scenario`` (None: the paper's Section 5) with the generated C
    controller (a progress bar on a terminal unless ``quiet``).

    ``duration`` [s], ``rate`` [Hz] (Ts = 1/rate), ``precision`` "double" | "float" of the
    controller (the plant is always double), ``workdir``: where the build lives (reused by
    content hash), ``log_period`` [s] (rounded to a whole number of samples, ≥ 1),
    ``params``: :class:`ControllerParams` (None = the scenario's; its N_h is the generated
    one). Keyword-only: ``variant`` "speed" | "size"; ``n_sub`` plant RK4 steps per sample
    (None = :func:`plant_substeps`, as the Python simulation); ``disturbance_gain`` (None =
    the scenario's; 1 = τ_ed on); ``source``: a generated tree of the scenario (None =
    :func:`scenario_tree`).

    Returns (columns, rows): ``annsym.closed_loop.log_columns(n, m, p)`` and an array with
    one row per log time t_k = k·log_period, k = 0 … round(duration/log_period), values
    at the start of each interval (τ: the torque applied over that sample). Raises
    :class:`ClosedLoopCError` when the example fails (rows so far attached).
    """
    if precision not in ("double", "float"):
        raise ValueError(f"precision must be 'double' or 'float', got {precision!r}")
    if not (rate > 0 and np.isfinite(rate)):
        raise ValueError(f"rate must be a finite number > 0 Hz, got {rate}")
    scenario = scenario if scenario is not None else Scenario()
    if params is not None and params != scenario.params:
        scenario = scenario.with_values(params=params)
    params = scenario.params
    gain = scenario.disturbance_gain if disturbance_gain is None else disturbance_gain
    workdir = Path(workdir)
    workdir.mkdir(parents=True, exist_ok=True)
    tree = Path(source) if source is not None else scenario_tree(scenario)
    build_dir = cache_dir("c-build") if source is None else workdir / "c-build"
    exe = build_example(tree, f"{variant}_{precision}", build_dir, STRICT_FLAGS + OPT_FLAGS)
    if source is None:
        record(build_dir)  # the cache's: its objects and executables are entries of their own
    touch(exe)
    Ts = 1.0 / rate
    per_log = max(1, round(log_period / Ts))
    params_path = workdir / "params.txt"
    params_path.write_text(params_file_text(params, scenario) + sensing_file_text(scenario, Ts))
    cmd = [
        str(exe),
        "--duration",
        repr(float(duration)),
        "--rate",
        repr(float(rate)),
        "--log-period",
        repr(per_log * Ts),
        "--substeps",
        str(n_sub if n_sub is not None else plant_substeps(rate, scenario)),
        "--disturbance",
        repr(float(gain)),
        "--params",
        str(params_path),
    ]
    n_rows = round(duration / (per_log * Ts)) + 1
    if scenario.sensing.noise:  # the samples of the run, and one log interval to spare
        write_noise_file(scenario, workdir / "noise.bin", n_rows * per_log + 1)
        cmd += ["--noise", str(workdir / "noise.bin")]
    proc = run_counting_lines(cmd, n_rows, "C closed loop", quiet=quiet)
    columns, rows = parse_csv(proc.stdout)
    if proc.returncode != 0:
        msg = proc.stderr.strip() or f"exit status {proc.returncode}"
        raise ClosedLoopCError(f"C closed loop failed: {msg}", columns, rows, proc.returncode, proc.stderr)
    return columns, rows


def parse_csv(text: str) -> tuple[list[str], np.ndarray]:
    """(header, rows) of the example's CSV output (rows: float array, one per line)."""
    lines = [ln for ln in text.splitlines() if ln.strip()]
    if not lines:
        return [], np.zeros((0, 0))
    columns = lines[0].split(",")
    rows = [[float(x) for x in ln.split(",")] for ln in lines[1:]]
    rows = [r for r in rows if len(r) == len(columns)]  # a row cut short by an error is dropped
    return columns, np.array(rows, dtype=float).reshape(len(rows), len(columns))


__all__ = [
    "ClosedLoopCError",
    "params_file_text",
    "parse_csv",
    "plant_substeps",
    "run_closed_loop_c",
    "scenario_tree",
    "tree_key",
    "tree_scenario",
]
