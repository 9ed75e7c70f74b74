"""The paper's Section 5 scenario in closed loop, both time semantics (SPEC §7)."""

from __future__ import annotations

import numpy as np
import pytest

from annsym.params import ControllerParams
from annsym.scenario import Scenario
from sim.outputs import summary
from sim.simulate import SimulationConfig, simulate
from tests import tolerances as tol

pytestmark = pytest.mark.needs_tool("gcc")


@pytest.fixture(scope="module")
def continuous():
    return simulate(None, SimulationConfig(), quiet=True)


@pytest.fixture(scope="module")
def sampled():
    return simulate(None, SimulationConfig(mode="sampled"), quiet=True)


def test_paper_initial_error(continuous):
    """Section 5: x(0) = (0.4521, −0.1500, 0.4318) and x_d(0) give e1(0) = (0.0500, 0.0501, 0.0500)."""
    np.testing.assert_array_equal(np.round(continuous.block("e1")[0], 4), [0.0500, 0.0501, 0.0500])


@pytest.mark.parametrize("run", ["continuous", "sampled"])
def test_paper_scenario_is_ultimately_bounded(run, request):
    """Theorem 1 / Figs. 2–3: every sample finite, and max |e1| for t ≥ 1 s below 1 cm."""
    result = request.getfixturevalue(run)
    assert np.all(np.isfinite(result.rows))
    assert result.column("t")[-1] == pytest.approx(10.0)
    s = summary(result)
    assert s["max_abs_e1_after_1s"] < 0.01


def test_sampled_tracks_like_continuous(continuous, sampled):
    """At the default controller rate the sampled form stays within 2× the continuous
    form's max |e1| for t ≥ 1 s, and its torques do not chatter (mean |Δτ| per 1 ms log
    step below 0.1 N m on every joint)."""
    sc, ss = summary(continuous), summary(sampled)
    assert ss["max_abs_e1_after_1s"] <= 2 * sc["max_abs_e1_after_1s"]
    assert max(ss["tau_chatter_after_1s_per_joint"]) < 0.1


def test_continuous_step_converged(continuous):
    """The continuous RK4 step is small enough: halving it changes e1 by < 1 µm."""
    half = simulate(None, SimulationConfig(duration=2.0, continuous_step=continuous.timing.dt / 2), quiet=True)
    n = len(half.rows)
    np.testing.assert_allclose(half.block("e1"), continuous.block("e1")[:n], atol=tol.CONTINUOUS_STEP_E1_ABS)


@pytest.mark.parametrize("mode", ["sampled", "continuous"])
def test_projection_keeps_bounds(mode):
    """(25)–(29) with small bounds that the weights reach: φ̂ stays in its box and both
    traces stay ≤ their bounds — at every sample exactly (sampled) or up to the RK4 error
    (continuous)."""
    params = ControllerParams(W_m=2.0, V_m=0.05, init="random", init_scale=0.01, seed=1)
    result = simulate(Scenario(params=params), SimulationConfig(mode=mode, duration=3.0), quiet=True)
    for col, bound in (("trace_W", params.W_m), ("trace_V", params.V_m)):
        tr = result.column(col)
        assert tr.max() >= bound * (1 - 1e-6), f"{col} never reached its bound: the test exercises nothing"
        if mode == "sampled":
            assert tr.max() <= bound * (1 + tol.TRACE_ON_BOUND_REL)
        else:
            # The step that crosses the bound overshoots by at most its own growth (the
            # projection starts at the bound); from then on (26)/(27) hold the trace.
            assert tr.max() - bound <= np.max(np.diff(tr))
            on = tr[:-1] >= bound
            assert np.all(np.diff(tr)[on] <= tol.CONTINUOUS_TRACE_HOLD_REL * bound)
    phi = result.block("phi_hat")
    assert np.all(phi >= np.array(params.phi_lo)) and np.all(phi <= np.array(params.phi_hi))


def test_zero_initial_weights_keep_neurons_identical():
    """SPEC §6: with Ŵ1(0) = V̂1(0) = 0 every hidden neuron gets the same input and update,
    so all rows of V̂1 and the matching columns of Ŵ1 stay identical; random V̂1(0) breaks it."""
    zero = simulate(None, SimulationConfig(mode="sampled", duration=1.0), quiet=True).final_state
    assert np.abs(zero["V"]).max() > 0 and np.abs(zero["W"][:, 1:]).max() > 0
    rel = tol.NEURON_SYMMETRY_REL
    np.testing.assert_allclose(zero["V"], np.broadcast_to(zero["V"][0], zero["V"].shape), rtol=rel, atol=0)
    W = zero["W"][:, 1:]
    np.testing.assert_allclose(W, np.broadcast_to(W[:, :1], W.shape), rtol=rel, atol=0)
    rand = simulate(
        Scenario(params=ControllerParams(init="random", seed=2)),
        SimulationConfig(mode="sampled", duration=1.0),
        quiet=True,
    )
    V = rand.final_state["V"]
    assert np.min(np.ptp(V, axis=0)) > 1e-3


#: the pinned figures against a rerun: the same expressions; only the compiled rollout's
#: rounding may differ on another processor (gcc -O3 -march=native contracts multiply-adds
#: where the CPU has FMA: ~1e-13 relative), far below any change of the model or controller.
PINNED_REL = 1e-9


@pytest.mark.parametrize("run", ["continuous", "sampled"])
def test_paper_results_are_pinned(run, request):
    """The paper's Section 5 results (tests/data/paper_section5.json, written by the code before
    the Scenario refactor) are unchanged: max and RMS |e1| after 1 s, final e1, τ, φ̂(10 s) and
    the traces, ≤ PINNED_REL relative."""
    import json
    from pathlib import Path

    pinned = json.loads((Path(__file__).parents[1] / "data" / "paper_section5.json").read_text())["runs"][run]
    now = summary(request.getfixturevalue(run))
    for key, want in pinned.items():
        np.testing.assert_allclose(np.array(now[key]), np.array(want), rtol=PINNED_REL, atol=0, err_msg=key)
