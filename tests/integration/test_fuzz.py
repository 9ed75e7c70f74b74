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

from codegen.fuzz import CORPUS_SCRIPT, DEFAULT_BUILDS, run_fuzz

#: wall time of the bounded run [s], every build fuzzed for this long, in parallel
FUZZ_TEST_SECONDS = 60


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


@pytest.mark.needs_tool("clang")
def test_bounded_fuzz_run_keeps_the_contract(tmp_path):
    """Fuzz speed_double and speed_float for FUZZ_TEST_SECONDS from the seed corpus: no
    input breaks the contract of annsym.h, and the run explored beyond the seeds."""
    results = run_fuzz(DEFAULT_BUILDS, FUZZ_TEST_SECONDS, workdir=tmp_path, corpus_root=tmp_path / "corpus")
    for r in results:
        assert r.ok, f"{r.build}: {r.failures or r.returncode}; inputs {r.crashes}; log {r.log}"
        assert r.executions > 0 and r.cov > 0, f"{r.build}: no executions recorded; log {r.log}"
