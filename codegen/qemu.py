"""The closed loop on an emulated microcontroller: QEMU runs ``firmware.elf`` on the board of
its target (:mod:`codegen.embedded.targets`: ``mps2-an386`` for the Cortex-M4F, ``mps2-an500``
for the Cortex-M7, ``virt`` for RISC-V rv32imafc).

**Where the plant runs**: the whole closed loop is inside the firmware — the controller from
``libannsym.a`` and the scenario's plant generated from the registry's ``plant_step``
(:mod:`codegen.embedded.plant`: its robot, friction, disturbance, trajectory and q(0)), both in
the build's precision but for the plant's state (q, q̇), which is double. Any
:class:`annsym.scenario.Scenario` runs (the paper's Section 5 by default); the firmware is
compiled for its structure (:func:`build_scenario`) and its parameters reach the program in
a parameter file. The firmware prints its log over
semihosting; each number is the hexadecimal bit pattern of an ``annsym_real``, so nothing is lost
in formatting. :func:`run_closed_loop_host` runs the very same program built for the host,
the reference the firmware's τ sequence is compared with.

**Instructions per step**: QEMU runs with ``-icount shift=7`` (every guest instruction advances
virtual time by exactly 128 ns, so a run is deterministic) and the firmware reads its
timer (SysTick on the Cortex-M, the cycle CSR on RISC-V) around every ``annsym_step``.
The boards clock SysTick at 25 MHz (40 ns a tick), so
shift 7 (128 ns an instruction) makes a tick 1/3.2 instruction and every single call is
resolved to within one instruction (shift 0 would resolve only 40); QEMU 7.2 advances
RISC-V's cycle CSR with virtual time under ``-icount`` (128 counts an instruction at shift 7,
measured by the calibration), so the same shift resolves it exactly. The counts are checked
against QEMU's execution log by the tests. The tick-to-instruction ratio
is not assumed: the firmware first times ``annsym_calib_loop`` for two iteration counts, the
instructions per iteration are counted in its disassembly, and the slope gives instructions
per tick.

Every QEMU invocation is ``-nographic`` with no network, no serial port, no monitor, and a
timeout.
"""

from __future__ import annotations

import math
import re
import shutil
import subprocess
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from annsym.closed_loop import log_columns, scenario_substeps
from annsym.params import ControllerParams
from annsym.scenario import Scenario
from codegen.embedded.build import BuildResult, build_cached
from codegen.embedded.plant import params_vector
from codegen.embedded.targets import DEFAULT_TARGET, embedded_target
from codegen.embedded.toolchain import ToolchainError, disassemble, toolchain
from codegen.host import tree_scenario
from codegen.progress import run_counting_lines

#: Bytes of an ``annsym_real`` per precision (the program prints its values as these bits).
REAL_BYTES = {"float": 4, "double": 8}

#: Virtual nanoseconds per guest instruction is 2**ICOUNT_SHIFT: 128 ns, 3.2 SysTick ticks of
#: the board's 25 MHz clock, so that every count of instructions is resolved exactly.
ICOUNT_SHIFT = 7

#: SysTick period of mps2-an386 and mps2-an500 [ns]: their 25 MHz processor clock
SYSTICK_PERIOD_NS = 40


#: Wall-clock allowance of one QEMU run: a fixed part plus a part per million guest
#: instructions (estimated before the run; QEMU executes hundreds of millions per second).
QEMU_TIMEOUT_BASE_S = 60.0
QEMU_TIMEOUT_PER_MINSN_S = 0.05

#: Rough guest instructions per sample, for the timeout only: controller plus 4 plant
#: dynamics evaluations per RK4 sub-step.
_EST_INSN_PER_SAMPLE = 300_000
_EST_INSN_PER_SUBSTEP = 40_000


class FirmwareError(RuntimeError):
    """The firmware (or the host program) failed or printed something unexpected."""


class FirmwareStoppedError(FirmwareError):
    """The program stopped on an error record (``X code message``): ``code`` the signed
    status (a negative ``ANNSYM_ERR_*`` of ``annsym_step``, or 1/2 for a start-up error),
    ``message`` its text, ``columns`` and ``rows`` what was logged before (parsed)."""

    def __init__(self, code: int, message: str, columns: list[str], rows: np.ndarray) -> None:
        self.code, self.message, self.columns, self.rows = code, message, columns, rows
        where = f" after the row at t = {rows[-1, 0]:.9g} s" if len(rows) else " before the first row"
        super().__init__(f"stopped{where} with status {code}: {message}")


def _signed(text: str) -> int:
    """The status printed as an unsigned 64-bit integer, as the signed int it was."""
    value = int(text)
    return value - (1 << 64) if value >= 1 << 63 else value


@dataclass(frozen=True)
class ClosedLoopRun:
    """What one run of the closed-loop program reported.

    ``rows``: one row per log period (:func:`annsym.closed_loop.log_columns`), float64
    holding the program's exact values; ``calibration``: ``(iterations, ticks)`` of the
    calibration loop; ``overhead``: ``(count, ticks)`` of empty timed regions;
    ``step_ticks``: ``(count, sum, min, max)`` of ticks spent in ``annsym_step``;
    ``stack_painted``: the most stack [bytes] an ``annsym_step`` call wrote (painted-stack
    measurement of the embedded targets; None on the host).
    """

    columns: list[str]
    rows: np.ndarray
    real_bytes: int
    calibration: list[tuple[int, int]]
    overhead: tuple[int, int]
    step_ticks: tuple[int, int, int, int]
    stack_painted: int | None = None


@dataclass(frozen=True)
class ClosedLoopArgs:
    """The program's command line for a run (see closed_loop_main.c)."""

    n_rows: int
    samples_per_log: int
    n_sub: int
    Ts: float
    gain: float
    params_file: Path | None = None
    #: change a parameter before every sample (closed_loop_main.c's CHANGE): the regime in
    #: which every annsym_step validates its parameters anew
    change_params: bool = False

    def argv(self, real_bytes: int) -> list[str]:
        args = [
            str(self.n_rows),
            str(self.samples_per_log),
            str(self.n_sub),
            _bits(self.Ts, real_bytes),
            _bits(self.gain, real_bytes),
        ]
        if self.params_file is not None:
            path = str(Path(self.params_file).resolve())
            if any(c in path for c in " ,"):
                raise ValueError(f"the parameter file's path must not contain spaces or commas: {path}")
            args.append(path)
        elif self.change_params:
            args.append("-")
        if self.change_params:
            args.append("1")
        return args

    def with_params(
        self, params: ControllerParams | None, workdir: Path, real_bytes: int = 4, scenario: Scenario | None = None
    ) -> ClosedLoopArgs:
        """These arguments with ``params`` (None: the generated defaults) written to a
        parameter file in ``workdir``, laid out for the robot and N_h of ``scenario`` (None:
        the paper's)."""
        if params is None:
            return self
        return replace(self, params_file=write_params_file(params, Path(workdir), real_bytes, scenario))

    @property
    def n_samples(self) -> int:
        return (self.n_rows - 1) * self.samples_per_log + 1


def write_params_file(
    params: ControllerParams, workdir: Path, real_bytes: int = 4, scenario: Scenario | None = None
) -> Path:
    """The parameter file of ``params`` (raw values in the build's precision, the order of
    :func:`codegen.embedded.plant.params_layout`); checked like the simulation checks them."""
    values = params_vector(params, scenario).astype({4: "<f4", 8: "<f8"}[real_bytes])
    workdir.mkdir(parents=True, exist_ok=True)
    path = workdir / "params.bin"
    path.write_bytes(values.tobytes())
    return path


def _bits(value: float, real_bytes: int) -> str:
    if real_bytes == 4:
        return f"{int(np.float32(value).view(np.uint32)):08x}"
    return f"{int(np.float64(value).view(np.uint64)):016x}"


def closed_loop_args(
    duration: float,
    rate: float,
    log_period: float,
    disturbance: bool | float = True,
    scenario: Scenario | None = None,
) -> ClosedLoopArgs:
    """Rows at t = 0, Δ, …, duration as the simulation logs them (sim.simulate): Δ rounded
    to whole samples, plant sub-steps by :func:`annsym.closed_loop.scenario_substeps` of
    ``scenario`` (None: the paper's); ``disturbance`` the gain of τ_ed (True = 1, False = 0,
    or a number ≥ 0)."""
    for name, value in (("duration", duration), ("rate", rate), ("log_period", log_period)):
        if not (math.isfinite(value) and value > 0):
            raise ValueError(f"{name} must be a finite number > 0, got {value!r}")
    gain = float(disturbance)
    if not (math.isfinite(gain) and gain >= 0):
        raise ValueError(f"disturbance gain must be a finite number >= 0, got {disturbance!r}")
    Ts = 1.0 / rate
    per_log = max(1, round(log_period / Ts))
    n_sub = scenario_substeps(scenario if scenario is not None else Scenario(), Ts)
    n_rows = max(1, round(duration / (per_log * Ts))) + 1
    return ClosedLoopArgs(n_rows, per_log, n_sub, Ts, gain)


def parse_output(text: str, columns: list[str]) -> ClosedLoopRun:
    """Parse the program's records (see closed_loop_main.c); raises :class:`FirmwareError`
    on an error record, a missing END or a malformed line."""
    lines = text.splitlines()
    header = next((i for i, line in enumerate(lines) if line.startswith("annsym-closed-loop ")), None)
    if header is None:
        raise FirmwareError("no output header from the program:\n" + "\n".join(lines[-10:]))
    _, version, real_bytes, n_cols = lines[header].split()
    if version != "1" or int(n_cols) != len(columns):
        raise FirmwareError(f"unexpected output header {lines[header]!r} for {len(columns)} columns")
    nbytes = int(real_bytes)
    dtype = {4: np.uint32, 8: np.uint64}[nbytes]
    view = {4: np.float32, 8: np.float64}[nbytes]
    rows, calibration, overhead, steps, done, painted = [], [], None, None, False, None
    for line in lines[header + 1 :]:
        kind, *fields = line.split()
        if kind == "R":
            if len(fields) != len(columns):
                raise FirmwareError(f"row with {len(fields)} values, expected {len(columns)}")
            rows.append(np.array([int(f, 16) for f in fields], dtype=dtype).view(view))
        elif kind == "C":
            calibration.append((int(fields[0]), int(fields[1])))
        elif kind == "O":
            overhead = (int(fields[0]), int(fields[1]))
        elif kind == "S":
            steps = tuple(int(f) for f in fields)
        elif kind == "K":
            painted = int(fields[0])
        elif kind == "X":
            data = np.array(rows, dtype=np.float64) if rows else np.empty((0, len(columns)))
            raise FirmwareStoppedError(_signed(fields[0]) if fields else 1, " ".join(fields[1:]), columns, data)
        elif kind == "END":
            done = True
            break
        else:
            raise FirmwareError(f"unexpected output line {line[:80]!r}")
    if not done or overhead is None or steps is None:
        raise FirmwareError("program output ended early:\n" + "\n".join(lines[-5:]))
    data = np.array(rows, dtype=np.float64) if rows else np.empty((0, len(columns)))
    return ClosedLoopRun(columns, data, nbytes, calibration, overhead, steps, painted)  # type: ignore[arg-type]


def qemu_command(elf: Path, argv: list[str], target: str = DEFAULT_TARGET) -> list[str]:
    """The QEMU command line for ``target``: its board, deterministic instruction counting,
    semihosting for I/O and the command line, no display, network, serial port or monitor."""
    spec = embedded_target(target)
    program = [f"arg={elf.name}"] if spec.argv0 else []
    console = ["chardev=semihost"] if spec.console_chardev else []
    semihosting = ",".join(["enable=on", "target=native", *console, *program, *(f"arg={a}" for a in argv)])
    chardev = ["-chardev", "stdio,id=semihost,signal=off"] if spec.console_chardev else []
    return [
        spec.qemu,
        *spec.machine,
        "-nographic",
        "-monitor",
        "none",
        "-serial",
        "none",
        "-net",
        "none",
        "-icount",
        f"shift={ICOUNT_SHIFT}",
        *chardev,
        "-semihosting-config",
        semihosting,
        "-kernel",
        str(elf),
    ]


def _timeout(args: ClosedLoopArgs) -> float:
    insn = args.n_samples * (_EST_INSN_PER_SAMPLE + args.n_sub * _EST_INSN_PER_SUBSTEP)
    return QEMU_TIMEOUT_BASE_S + QEMU_TIMEOUT_PER_MINSN_S * insn / 1e6


def _run(cmd: list[str], timeout: float, what: str, n_rows: int, quiet: bool) -> str:
    """The program's stdout (a progress bar of its ``n_rows`` rows on a terminal unless
    ``quiet``); a non-zero exit raises :class:`FirmwareError`, except when the program printed
    an error record (``X ...``): then its output is returned for :func:`parse_output` to report
    the record and the rows before it."""
    try:
        proc = run_counting_lines(cmd, n_rows, what, quiet=quiet, timeout=timeout)
    except subprocess.TimeoutExpired as exc:
        raise FirmwareError(f"{what} did not finish within {timeout:.0f} s") from exc
    if proc.returncode != 0 and not any(line.startswith("X") for line in proc.stdout.splitlines()):
        stderr = "\n".join(
            line
            for line in proc.stderr.splitlines()
            if "has no peer" not in line  # the board's unused NIC
        )
        tail = "\n".join(proc.stdout.splitlines()[-5:])
        raise FirmwareError(f"{what} exited with status {proc.returncode}:\n{tail}\n{stderr}".rstrip())
    return proc.stdout


def _columns(scenario: Scenario | None) -> list[str]:
    desc = (scenario if scenario is not None else Scenario()).robot
    return log_columns(desc.n, desc.m, desc.p)


def run_firmware(
    elf: Path,
    args: ClosedLoopArgs,
    real_bytes: int = 4,
    scenario: Scenario | None = None,
    target: str = DEFAULT_TARGET,
    *,
    quiet: bool = True,
) -> ClosedLoopRun:
    """Run ``elf`` (built for ``target`` and ``scenario``, None: the paper's) on QEMU with
    ``args`` (a progress bar on a terminal unless ``quiet``); parse its output."""
    spec = embedded_target(target)
    if shutil.which(spec.qemu) is None:
        raise ToolchainError(f"{spec.qemu} not found; install with: {spec.qemu_install}")
    columns = _columns(scenario)
    cmd = qemu_command(elf, args.argv(real_bytes), target)
    out = _run(cmd, _timeout(args), f"QEMU ({elf.name})", args.n_rows, quiet)
    return parse_output(out, columns)


def run_host_program(
    program: Path, args: ClosedLoopArgs, real_bytes: int = 4, scenario: Scenario | None = None, *, quiet: bool = True
) -> ClosedLoopRun:
    """Run the host build of the closed-loop program with ``args`` (a progress bar on a
    terminal unless ``quiet``); parse its output."""
    columns = _columns(scenario)
    out = _run([str(program), *args.argv(real_bytes)], _timeout(args), program.name, args.n_rows, quiet)
    return parse_output(out, columns)


# --- instruction counting ------------------------------------------------------------------

CALIB_SYMBOL = "annsym_calib_loop"


@dataclass(frozen=True)
class Calibration:
    """Guest instructions per SysTick tick, from the calibration loop.

    ``loop_body``: instructions per iteration, counted in the disassembly (from the target
    of the backward branch to the branch); ``insn_per_tick`` = loop_body × Δiterations /
    Δticks between the two timed runs (fixed costs cancel in the difference).
    """

    loop_body: int
    insn_per_tick: float
    overhead_ticks: float


def loop_body_instructions(disassembly: list[str]) -> int:
    """Instructions of the one loop in ``disassembly`` ("addr: mnemonic operands" lines):
    from the target of its backward conditional branch up to and including the branch."""
    addrs = [int(line.split(":")[0], 16) for line in disassembly]
    for i, line in enumerate(disassembly):
        # Thumb-2 "bne.n 1c <...>", RISC-V "bnez a0,8000001c <...>"
        branch = r"b(?:ne|eq|cs|cc|mi|pl|hi|ls|ge|lt|gt|le|nez|eqz|ltz|gez|gtz|lez)(?:\.n|\.w)?"
        m = re.match(rf"[0-9a-f]+:\s+{branch}\s+(?:[a-z][a-z0-9]*,\s*)*([0-9a-f]+)", line)
        if m and int(m.group(1), 16) <= addrs[i]:
            return i - addrs.index(int(m.group(1), 16)) + 1
    raise FirmwareError(f"no backward branch in the calibration loop:\n{chr(10).join(disassembly)}")


def calibrate(elf: Path, run: ClosedLoopRun, target: str = DEFAULT_TARGET) -> Calibration:
    """The tick-to-instruction ratio of ``run`` of ``elf`` built for ``target`` (see
    :class:`Calibration`)."""
    body = loop_body_instructions(disassemble(toolchain(target), elf, CALIB_SYMBOL))
    if len(run.calibration) < 2:
        raise FirmwareError("the firmware reported fewer than two calibration runs")
    (n1, t1), (n2, t2) = run.calibration[0], run.calibration[-1]
    if t2 <= t1:
        raise FirmwareError(f"calibration ticks do not grow with the loop length: {run.calibration}")
    count, ticks = run.overhead
    return Calibration(body, body * (n2 - n1) / (t2 - t1), ticks / count)


@dataclass(frozen=True)
class StepCost:
    """Guest instructions per ``annsym_step`` call on the emulated target (mean, min, max
    over the run), net of the timer-read overhead, and the calibration used."""

    mean: float
    min: float
    max: float
    steps: int
    calibration: Calibration

    def max_rate_hz(self, clock_hz: float = 168e6, cpu_share: float = 0.5, insn_per_cycle: float = 1.0) -> float:
        """Highest control rate [Hz] if ``annsym_step`` may use ``cpu_share`` of a
        ``clock_hz`` core that retires ``insn_per_cycle`` instructions per cycle."""
        return clock_hz * insn_per_cycle * cpu_share / self.mean


def step_cost(elf: Path, run: ClosedLoopRun, target: str = DEFAULT_TARGET) -> StepCost:
    """Instructions per step from the timer totals of ``run``."""
    cal = calibrate(elf, run, target)
    count, total, lo, hi = run.step_ticks
    net = cal.overhead_ticks

    def insn(ticks: float) -> float:
        return max(0.0, (ticks - net) * cal.insn_per_tick)

    return StepCost(insn(total / count), insn(lo), insn(hi), count, cal)


# --- the closed loop ------------------------------------------------------------------------


def build_scenario(scenario: Scenario | None = None) -> Scenario:
    """The scenario the closed-loop program is compiled for: the structure and q(0) of
    ``scenario`` (None: the paper's) with the default parameters of its robot and N_h, derived
    ones included (:func:`codegen.host.tree_scenario`, as the host's trees), and disturbance
    gain 1. Gains, bounds and the gain of τ_ed reach the program at run time, so changing them
    never recompiles it."""
    return tree_scenario(scenario if scenario is not None else Scenario())


def firmware(
    workdir: Path,
    variant: str = "speed",
    precision: str = "float",
    scenario: Scenario | None = None,
    target: str = DEFAULT_TARGET,
) -> BuildResult:
    """The ``target`` build of ``scenario`` (None: the paper's) for ``variant`` (cached; see
    codegen.embedded.build and :func:`build_scenario`)."""
    embedded_target(target)
    return build_cached(target, precision, variant, Path(workdir), scenario=build_scenario(scenario))


def host_program(
    workdir: Path, variant: str = "speed", precision: str = "float", scenario: Scenario | None = None
) -> BuildResult:
    """The host build of the same closed-loop program (cached)."""
    return build_cached("host", precision, variant, Path(workdir), scenario=build_scenario(scenario))


def scenario_args(
    scenario: Scenario | None,
    duration: float,
    rate: float,
    workdir: Path,
    log_period: float = 1e-3,
    *,
    params: ControllerParams | None = None,
    disturbance: bool = True,
    real_bytes: int = 4,
) -> ClosedLoopArgs:
    """The program's arguments for the closed loop of ``scenario`` (None: the paper's):
    its parameters (or ``params``; N_h must be the scenario's) in a parameter file unless
    they are the compiled defaults, its disturbance gain (0 without ``disturbance``)."""
    scenario = scenario if scenario is not None else Scenario()
    params = params if params is not None else scenario.params
    gain = scenario.disturbance_gain if disturbance else 0.0
    args = closed_loop_args(duration, rate, log_period, gain, scenario)
    if params == build_scenario(scenario).params:
        return args
    return args.with_params(params, Path(workdir), real_bytes, scenario)


def run_closed_loop_qemu(
    duration: float,
    rate: float,
    workdir: Path,
    log_period: float = 1e-3,
    variant: str = "speed",
    *,
    params: ControllerParams | None = None,
    disturbance: bool = True,
    scenario: Scenario | None = None,
    target: str = DEFAULT_TARGET,
    precision: str = "float",
    quiet: bool = True,
) -> tuple[list[str], np.ndarray]:
    """The sampled closed loop of ``scenario`` (None: the paper's Section 5) on the emulated
    ``target`` (default the Cortex-M4F) in ``precision`` (one of the target's
    :attr:`~codegen.embedded.targets.EmbeddedTarget.precisions`).

    ``duration`` [s] simulated time; ``rate`` [Hz] controller rate; ``workdir`` for the
    generated sources and the parameter file; ``log_period`` [s] between rows (rounded to
    whole samples); ``variant`` "speed" or "size"; ``params`` the controller parameters
    (None: the scenario's; N_h must be the scenario's, the size of the compiled C);
    ``disturbance`` the scenario's τ_ed (at its gain) on or off; ``quiet`` False shows a progress
    bar on a terminal. Returns the column names of
    :func:`annsym.closed_loop.log_columns` for the scenario's robot and one row per log
    period, t = 0 … duration.
    """
    if scenario is not None and scenario.sensing.active:
        raise ValueError("sensing: the firmware has ideal sensors; run sensing with the python or c backend")
    spec = embedded_target(target)
    if precision not in spec.precisions:
        raise ValueError(f"precision {precision!r}: the {target} closed loop runs {' or '.join(spec.precisions)}")
    real_bytes = REAL_BYTES[precision]
    args = scenario_args(
        scenario, duration, rate, workdir, log_period, params=params, disturbance=disturbance, real_bytes=real_bytes
    )
    elf = firmware(workdir, variant, precision, scenario, target).program
    result = run_firmware(elf, args, real_bytes, scenario, target, quiet=quiet)
    return result.columns, result.rows


def run_closed_loop_host(
    duration: float,
    rate: float,
    workdir: Path,
    log_period: float = 1e-3,
    variant: str = "speed",
    *,
    params: ControllerParams | None = None,
    disturbance: bool = True,
    scenario: Scenario | None = None,
    precision: str = "float",
    quiet: bool = True,
) -> tuple[list[str], np.ndarray]:
    """The same closed-loop program built for the host (in ``precision``): the reference for
    :func:`run_closed_loop_qemu` (same arguments)."""
    real_bytes = REAL_BYTES[precision]
    args = scenario_args(
        scenario, duration, rate, workdir, log_period, params=params, disturbance=disturbance, real_bytes=real_bytes
    )
    program = host_program(workdir, variant, precision, scenario).program
    result = run_host_program(program, args, real_bytes, scenario, quiet=quiet)
    return result.columns, result.rows
