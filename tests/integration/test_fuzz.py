"""A bounded libFuzzer run over the C API (issue 6: fuzzing).

The harness (tests/fuzz/annsym_fuzz.c) aborts when the contract of annsym.h breaks: a
non-finite τ, a state outside (28)–(29) after any step (annsym_check_state), a failed step
that changed the adaptive state, a step that accepted invalid parameters, a non-finite
input not answered with ANNSYM_ERR_INPUT and the safe torque −K2·q̇, or any AddressSanitizer
/ UndefinedBehaviorSanitizer report (float division by zero included).
"""

from __future__ import annotations

import importlib.util
import sys

import pytest

from annsym.params import ControllerParams
from annsym.robots import PLANAR2
from annsym.scenario import Scenario
from codegen.fuzz import CORPUS_SCRIPT, DEFAULT_BUILDS, run_fuzz, scenario_header

#: wall time of the bounded run [s], every build fuzzed for this long, in parallel
FUZZ_TEST_SECONDS = 60
#: wall time of the smoke run on another robot [s]
FUZZ_SMOKE_SECONDS = 5


def _corpus():
    spec = importlib.util.spec_from_file_location("annsym_fuzz_corpus_test", CORPUS_SCRIPT)
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module
    spec.loader.exec_module(module)
    return module


def test_seed_programs_encode_their_operations():
    """The seed encoder writes the harness's format: header (flags, edits) then ops."""
    corpus = _corpus()
    p = corpus.Program().step(qd=(corpus.Value.NAN, corpus.Value.NOMINAL, corpus.Value.power(6)))
    assert p.encode() == bytes([0, 0, 0, 0b10, 3, 0, 11, 36])
    edits = corpus.Program(edits=[("Ts", 0, corpus.Value.ZERO)]).encode()
    assert edits == bytes([0, 1, corpus.FIELDS.index("Ts"), 0, 6])
    seeds = corpus.seeds()
    assert len(seeds) > 30 and all(0 < len(s) <= 4096 for s in seeds.values())


def test_seed_programs_take_the_robots_sizes():
    """An edited vector carries one value per entry: n for q and q̇, m for the task-space
    ones (values repeated or cut); the paper's sizes are the default."""
    corpus = _corpus()
    v = corpus.Value
    p = corpus.Program(n=2, m=1).step(q=(v.NAN, v.ZERO, v.NAN), x=(v.POS_INF, v.ZERO))
    assert p.encode() == bytes([0, 0, 0, 0b101, 3, 6, 4])
    assert corpus.seeds(3, 3, 4) == corpus.seeds()
    small = corpus.seeds(2, 2, 2)
    assert small.keys() == corpus.seeds().keys() and len(small["huge_q"]) < len(corpus.seeds()["huge_q"])


def test_nominal_sample_of_the_paper(tmp_path):
    """The harness starts from the scenario's first sample; for the paper's: q = 0, x(0) =
    h(0), the line at t = 0 (the values the harness used to hard-code)."""
    header = (scenario_header(Scenario(), tmp_path) / "annsym_fuzz_scenario.h").read_text()
    nominal = "{{0.0, 0.0, 0.0}, {0.0, 0.0, 0.0}, {0.4521, -0.15005, 0.4318}, {0.4021, -0.2001, 0.3818}, "
    assert f"#define ANNSYM_FUZZ_NOMINAL_INPUT {nominal}{{0.01, 0.03, 0.02}}, {{0.0, 0.0, 0.0}}}}" in header


@pytest.mark.needs_tool("clang")
def test_bounded_fuzz_run_keeps_the_contract(tmp_path):
    """Fuzz speed_double and speed_float for FUZZ_TEST_SECONDS from the seed corpus: no
    input breaks the contract of annsym.h, and the run explored beyond the seeds."""
    results = run_fuzz(DEFAULT_BUILDS, FUZZ_TEST_SECONDS, workdir=tmp_path, corpus_root=tmp_path / "corpus")
    for r in results:
        assert r.ok, f"{r.build}: {r.failures or r.returncode}; inputs {r.crashes}; log {r.log}"
        assert r.executions > 0 and r.cov > 0, f"{r.build}: no executions recorded; log {r.log}"


@pytest.mark.needs_tool("clang")
def test_fuzz_smoke_on_another_robot(tmp_path):
    """The harness, its seeds and its first sample follow the scenario: planar2 (n = m = p =
    2) with N_h = 12 fuzzed for FUZZ_SMOKE_SECONDS keeps the contract of annsym.h."""
    scenario = Scenario(robot=PLANAR2, params=ControllerParams.for_robot(PLANAR2, N_h=12))
    (r,) = run_fuzz(
        ("speed_float",), FUZZ_SMOKE_SECONDS, workdir=tmp_path, corpus_root=tmp_path / "corpus", scenario=scenario
    )
    assert r.ok, f"{r.build}: {r.failures or r.returncode}; inputs {r.crashes}; log {r.log}"
    assert r.executions > 0 and r.cov > 0, f"no executions recorded; log {r.log}"
