"""Each exported Function (the controller's stages per variant, the plant and model
Functions), compiled from generated_c/ and loaded back with casadi.external, equals the
Python Function of the registry on seeded random inputs (double)."""

from __future__ import annotations

import shutil
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

from annsym.registry import registry
from codegen.compile import OPT_FLAGS, STRICT_FLAGS, compile_object, link
from codegen.generator import DEFAULT_OUT
from tests.tolerances import CODEGEN_EXTERNAL_REL

#: casadi.external reads the integer arrays (sparsity patterns) of a library as CasADi's own
#: casadi_int, long long; the generated files default to int (for the MCU) unless
#: casadi_int is defined, so the library for Python is built with CasADi's type.
PIC_FLAGS = (*STRICT_FLAGS, "-O2", "-fPIC", "-Dcasadi_int=long long int")
SAMPLES = 3


@pytest.fixture(scope="module")
def libraries(tmp_path_factory):
    """variant -> shared library with that variant's double controller and the host code."""
    if shutil.which("gcc") is None:
        pytest.skip("gcc not found; install with: apt-get install -y gcc")
    out = tmp_path_factory.mktemp("lib")
    sources = [f"{d}/{f}_casadi.c" for d, f in (("host", "annsym_plant"), ("host", "annsym_model"))]
    sources += [f"{v}_double/annsym_controller_casadi.c" for v in ("speed", "size")]
    with ThreadPoolExecutor(max_workers=2) as pool:
        objs = dict(
            zip(
                sources,
                pool.map(lambda rel: compile_object(DEFAULT_OUT / rel, out / Path(rel).parent, [], PIC_FLAGS), sources),
                strict=True,
            )
        )
    host = [objs[rel] for rel in sources if rel.startswith("host/")]
    return {
        variant: link(
            [objs[f"{variant}_double/annsym_controller_casadi.c"], *host],
            out / f"libannsym_{variant}.so",
            (*OPT_FLAGS, "-shared"),
        )
        for variant in ("speed", "size")
    }


def _inputs(f: ca.Function, rng: np.random.Generator) -> list[np.ndarray]:
    """Random inputs of plausible size: angles and rates O(1), lengths in the φ box,
    gains, bounds, traces and sums of squares positive, time steps small."""
    values = []
    for k in range(f.n_in()):
        name, shape = f.name_in(k), f.size_in(k)
        if name in ("phi", "phi_hat", "phi_lo", "phi_hi"):
            v = rng.uniform(0.05, 0.45, shape)
            v = {"phi_lo": np.zeros(shape), "phi_hi": np.full(shape, 0.5)}.get(name, v)
        elif name in ("Ts", "h"):
            v = np.full(shape, 2.5e-4)
        elif name in ("W", "V"):
            v = rng.uniform(-0.5, 0.5, shape)
        elif name in ("L_V", "acc"):
            v = rng.uniform(0.1, 10.0, shape)  # traces and sums of squares (acc: ControllerBuilder.COLUMN_SUMS)
        elif name in ("K1", "K2", "gamma_beta", "gamma_w", "gamma_v", "delta_M", "epsilon", "k_u", "W_m", "V_m"):
            v = rng.uniform(0.5, 2.0, shape) * {"K2": 50.0, "gamma_w": 10.0, "gamma_v": 10.0, "delta_M": 20.0}.get(
                name, 1.0
            )
            if name in ("W_m", "V_m"):
                v = rng.uniform(1.0, 100.0, shape)  # small enough that the projection acts sometimes
            if name == "epsilon":
                v = rng.uniform(0.05, 0.2, shape)
        elif name == "t":
            v = rng.uniform(0.0, 10.0, shape)
        elif name == "tau":
            v = rng.uniform(-50.0, 50.0, shape)
        elif name == "gain":
            v = np.ones(shape)
        else:
            v = rng.uniform(-1.0, 1.0, shape)
        values.append(np.asarray(v, dtype=float).reshape(shape))
    return values


def _cases():
    reg = registry()
    cases = [(variant, name) for variant in ("speed", "size") for name in registry(None, variant).stages]
    cases += [("speed", name) for name in [*reg.plant, *reg.model]]
    cases.append(("speed", "trajectory"))
    return cases


@pytest.mark.needs_tool("gcc")
@pytest.mark.parametrize(("variant", "name"), _cases())
def test_external_equals_python(libraries, variant, name, rng_seed):
    """registry(None, variant).all()[name] (and the scenario's trajectory) evaluated by the
    generated C equals the Python Function, every output, ≤ CODEGEN_EXTERNAL_REL relative to
    the output's largest entry."""
    reg = registry(None, variant)
    f = (reg.all() | reg.stages | reg.reference)[name]
    ext = ca.external(f"annsym_{name}", str(libraries[variant]))
    assert ext.name_in() == f.name_in() and ext.name_out() == f.name_out()
    rng = np.random.default_rng(rng_seed + sum(map(ord, name)))
    for _ in range(SAMPLES):
        args = _inputs(f, rng)
        want = [np.array(ca.densify(v)) for v in f.call(args)]
        got = [np.array(v) for v in ext.call(args)]
        for k, (g, w) in enumerate(zip(got, want, strict=True)):
            scale = max(float(np.max(np.abs(w))), np.finfo(float).tiny)
            assert np.all(np.isfinite(g)), (name, f.name_out(k))
            assert np.max(np.abs(g - w)) <= CODEGEN_EXTERNAL_REL * scale, (name, f.name_out(k))
