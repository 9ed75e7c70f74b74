"""The host side of the firmware protocol, without any tool: the run's timing agrees with
the simulation's, the output records are parsed exactly, the calibration loop is counted
from a disassembly, and the stack analysis walks GCC's call graph."""

from __future__ import annotations

import numpy as np
import pytest

from annsym.closed_loop import log_columns
from annsym.scenario import Scenario
from codegen import qemu
from codegen.embedded.toolchain import CallGraph, ToolchainError
from sim.simulate import SimulationConfig

COLUMNS = log_columns(3, 3, 4)


@pytest.mark.parametrize(
    ("duration", "rate", "log_period"), [(0.1, 4000.0, 1e-3), (1.0, 1000.0, 1e-3), (0.5, 3000.0, 2e-3)]
)
def test_timing_matches_simulation(duration, rate, log_period):
    """Rows, samples per row and plant sub-steps as sim.simulate has them (SPEC §7)."""
    args = qemu.closed_loop_args(duration, rate, log_period)
    timing = SimulationConfig(mode="sampled", duration=duration, rate=rate, log_period=log_period).timing(Scenario())
    assert args.samples_per_log == timing.steps_per_log
    assert args.n_sub == timing.n_sub
    assert args.Ts == timing.dt
    assert args.n_rows == max(1, round(duration / timing.log_period)) + 1


def _record(values: np.ndarray) -> str:
    return "R " + " ".join(f"{int(v):08x}" for v in values.astype(np.float32).view(np.uint32))


def test_parse_output_is_exact():
    """Rows come back bit for bit (hexadecimal float patterns), with the timing records."""
    rng = np.random.default_rng(7)
    rows = rng.normal(size=(3, len(COLUMNS))).astype(np.float32)
    text = "\n".join(
        ["noise before the header", f"annsym-closed-loop 1 4 {len(COLUMNS)}", "C 4096 205", "C 65536 3277", "O 256 3"]
        + [_record(r) for r in rows]
        + ["S 9 9000 990 1010", "END"]
    )
    run = qemu.parse_output(text, COLUMNS)
    assert run.rows.dtype == np.float64
    np.testing.assert_array_equal(run.rows, rows.astype(np.float64))
    assert run.calibration == [(4096, 205), (65536, 3277)]
    assert run.overhead == (256, 3)
    assert run.step_ticks == (9, 9000, 990, 1010)


@pytest.mark.parametrize(
    ("text", "message"),
    [
        (f"annsym-closed-loop 1 4 {len(COLUMNS)}\nO 1 0\nX -9 an input is not finite", "status -9"),
        (f"annsym-closed-loop 1 4 {len(COLUMNS)}\nO 1 0\nS 1 1 1 1", "ended early"),
        ("no header at all", "no output header"),
        (f"annsym-closed-loop 1 4 {len(COLUMNS)}\nR 00000000", "row with 1 values"),
    ],
)
def test_parse_output_errors(text, message):
    """An error record, a truncated run or a malformed row is an error, not data."""
    with pytest.raises(qemu.FirmwareError, match=message):
        qemu.parse_output(text, COLUMNS)


def test_loop_body_from_disassembly():
    """The loop body runs from the backward branch's target to the branch."""
    dis = ["100: subs r0, #1", "102: bne.n 100 <annsym_calib_loop>", "104: bx lr"]
    assert qemu.loop_body_instructions(dis) == 2
    dis = ["200: push {r4}", "202: nop", "204: subs r0, r0, #1", "206: nop", "208: bne.n 204 <x+0x4>", "20a: bx lr"]
    assert qemu.loop_body_instructions(dis) == 3
    with pytest.raises(qemu.FirmwareError):
        qemu.loop_body_instructions(["300: bx lr"])


def test_max_rate():
    """168 MHz, half the CPU, 1 instruction per cycle: 20 000 instructions → 4.2 kHz."""
    cal = qemu.Calibration(2, 40.0, 0.0)
    assert qemu.StepCost(20_000.0, 19_000.0, 21_000.0, 10, cal).max_rate_hz() == pytest.approx(4200.0)


def test_worst_stack(tmp_path):
    """Deepest path of frames below the root; externals counted 0 and named; recursion refused."""
    ci = tmp_path / "a.ci"
    ci.write_text(
        'graph: { title: "a.c"\n'
        'node: { title: "step" label: "step\\na.c:1:1\\n16 bytes (static)" }\n'
        'node: { title: "f" label: "f\\na.c:2:1\\n100 bytes (static)" }\n'
        'node: { title: "g" label: "g\\na.c:3:1\\n40 bytes (static)" }\n'
        'node: { title: "expf" label: "expf\\nmath.h:1:1" shape : ellipse }\n'
        'edge: { sourcename: "step" targetname: "f" label: "a.c:5:3" }\n'
        'edge: { sourcename: "step" targetname: "g" label: "a.c:6:3" }\n'
        'edge: { sourcename: "g" targetname: "expf" label: "a.c:7:3" }\n'
        "}\n"
    )
    graph = CallGraph.read([ci])
    assert graph.worst_stack("step") == (116, ["step", "f"], {"expf"})
    assert graph.callers_of("expf") == [("g", "a.c:7:3")]
    ci.write_text(ci.read_text().removesuffix("}\n") + 'edge: { sourcename: "f" targetname: "step" }\n}\n')
    with pytest.raises(ToolchainError, match="recursion"):
        CallGraph.read([ci]).worst_stack("step")
