"""The C code generator: registry Functions → ``generated_c/`` (one direction, deterministic).

Public API (used by ``annsym generate``, the tests and the embedded tooling):

- :func:`generate` ``(out_dir, precision, variant) -> dict`` — one self-contained
  controller build in ``out_dir``: ``annsym.h`` (the C API), ``annsym.c`` (its
  implementation: ``annsym_step`` calls the stages of ``controller_step`` in order, with
  pointers into the caller's memory, and updates the weights in place),
  ``annsym_controller_casadi.{c,h}`` (CasADi's C of the registry's stages),
  ``annsym_kernels.h`` (the kernels of the loops over the weights) and
  ``manifest.json``. Returns the build's manifest dict.
- :func:`generate_tree` ``(out_dir, builds) -> dict`` — the whole tree: one directory per
  build (named ``<variant>_<precision>``), ``host/`` (plant, model Functions and the
  closed-loop example, always double), ``Makefile``, ``CMakeLists.txt``, ``README.md`` and
  ``manifest.json``. With the defaults it reproduces the committed ``generated_c/`` byte for
  byte.
- :func:`context` — the one plain dict every template is rendered from (what
  ``manifest.json`` dumps, plus the content hashes of the files written).

Templates are ``codegen/templates/*.j2`` (jinja2, ``StrictUndefined``). Every file starts
with a "generated — do not edit" banner naming the command.
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

import casadi as ca
import jinja2
import numpy as np

import annsym
from annsym import strict_json
from annsym.closed_loop import log_columns
from annsym.layout import (
    MEASUREMENT_INPUTS,
    MEMORY_PORTS,
    PARAM_INPUTS,
    RULES,
    SAMPLE_PERIOD,
    STATE_PORTS,
    Port,
    param_inputs,
)
from annsym.registry import VARIANTS, registry
from annsym.scenario import Scenario
from annsym.sensing import sensing_columns
from codegen import casadi_export, outdir
from codegen.float32 import float_literal

PRECISIONS = ("double", "float")
#: the builds of the committed tree, in order
TREE_BUILDS: tuple[tuple[str, str], ...] = (
    ("speed", "double"),
    ("speed", "float"),
    ("size", "double"),
    ("size", "float"),
)
COMMAND = "annsym generate"
REPO_ROOT = Path(__file__).resolve().parents[1]
DEFAULT_OUT = REPO_ROOT / "generated_c"
TEMPLATES = Path(__file__).resolve().parent / "templates"

#: C file names of one controller build
BUILD_FILES = ("annsym.h", "annsym.c", "annsym_controller_casadi.c", "annsym_controller_casadi.h", "annsym_kernels.h")
#: C name of each entry kernel of the registry (annsym_kernels.h)
KERNEL_NAMES = {
    "ctl_update_entry": "annsym_k_update",
    "ctl_hidden_entry": "annsym_k_hidden",
    "ctl_sumsq_entry": "annsym_k_sumsq",
    "ctl_trace_entry": "annsym_k_trace",
    "ctl_sigmoid": "annsym_k_sigmoid",
    "ctl_bias": "annsym_k_bias",
    "ctl_column": "annsym_k_column",
}
HOST_DIR = "host"

#: Relative tolerance on the weighted traces of (29) in ``annsym_check_state`` and
#: ``annsym_init``, per precision. The traces are sums of up to N_h·N_z = 960 squares: their
#: rounding error is below N·eps relative (1.1e-13 double, 5.7e-5 float); the exact
#: projection of SPEC §7 rescales onto the bound with an expanded trace carrying the same
#: rounding. Observed on the bound (2 s, small W_m, V_m): 4e-15 double, 1.2e-6 float.
TRACE_RTOL = {"double": 1e-12, "float": 1e-4}

#: Validation of each runtime parameter (mirrors ``ControllerParams.__post_init__``):
#: rule ("positive": finite and > 0; "finite"; or the rule a Port carries, see
#: ``annsym.layout.RULES``: one rule for Python and C) and the error code it raises.
PARAM_RULES: dict[str, tuple[str, str]] = {
    "K1": ("positive", "ANNSYM_ERR_GAIN"),
    "K2": ("positive", "ANNSYM_ERR_GAIN"),
    "lambda": ("finite", "ANNSYM_ERR_PARAM"),
    "gamma_beta": ("positive", "ANNSYM_ERR_GAIN"),
    "gamma_w": ("positive", "ANNSYM_ERR_GAIN"),
    "gamma_v": ("positive", "ANNSYM_ERR_GAIN"),
    "W_m": ("positive", "ANNSYM_ERR_PARAM"),
    "V_m": ("positive", "ANNSYM_ERR_PARAM"),
    "delta_M": ("positive", "ANNSYM_ERR_PARAM"),
    "epsilon": ("positive", "ANNSYM_ERR_PARAM"),
    "k_u": ("positive", "ANNSYM_ERR_PARAM"),
    "phi_lo": ("finite", "ANNSYM_ERR_PARAM"),
    "phi_hi": ("finite", "ANNSYM_ERR_PARAM"),
    "dls_threshold": ("positive", "ANNSYM_ERR_PARAM"),
    "dls_damping": ("positive", "ANNSYM_ERR_PARAM"),
    "k_lambda": ("finite", "ANNSYM_ERR_PARAM"),
    "q_rest": ("finite", "ANNSYM_ERR_PARAM"),
} | {port.name: (port.rule, "ANNSYM_ERR_LIMIT") for port in PARAM_INPUTS if port.rule}

#: error codes of the C API: (name, value, message)
ERRORS: tuple[tuple[str, int, str], ...] = (
    ("ANNSYM_WARN_DAMPED", 1, "success; the Jacobian estimate was near-singular: qd_d came from damped least squares"),
    (
        "ANNSYM_WARN_SATURATED",
        2,
        "success; tau was limited to tau_max or by the rate limit dtau_max on at least one joint (annsym_sat)",
    ),
    ("ANNSYM_WARN_DAMPED_SATURATED", 3, "success; both ANNSYM_WARN_DAMPED and ANNSYM_WARN_SATURATED"),
    ("ANNSYM_OK", 0, "success"),
    ("ANNSYM_ERR_NULL", -1, "a required pointer argument is NULL"),
    ("ANNSYM_ERR_UNINIT", -2, "the state was not initialised by annsym_init"),
    (
        "ANNSYM_ERR_GAIN",
        -3,
        "a gain (K1, K2, gamma_beta, gamma_w, gamma_v) is not finite and > 0 (gamma_w, gamma_v at least REAL_MIN)",
    ),
    (
        "ANNSYM_ERR_PARAM",
        -4,
        "a parameter is invalid: W_m, V_m, delta_M, epsilon, k_u, dls_threshold, dls_damping must "
        "be finite and > 0 (W_m, V_m at least REAL_MIN / EPSILON, dls_threshold and dls_damping at "
        "least 16 sqrt(EPSILON)), lambda, phi_lo, phi_hi finite, phi_lo <= phi_hi",
    ),
    ("ANNSYM_ERR_SAMPLE_PERIOD", -5, "the sample period Ts is not finite and > 0"),
    ("ANNSYM_ERR_PHI0", -6, "the initial estimate phi0 is not finite or outside [phi_lo, phi_hi] (eq. 28)"),
    ("ANNSYM_ERR_W0", -7, "the initial weights W0 are not finite or Tr(W0 Gw^-1 W0^T) > W_m (eq. 29a)"),
    ("ANNSYM_ERR_V0", -8, "the initial weights V0 are not finite or Tr(V0 Gv^-1 V0^T) > V_m (eq. 29b)"),
    ("ANNSYM_ERR_INPUT", -9, "an input is not finite: state unchanged, safe torque returned"),
    (
        "ANNSYM_ERR_NUMERIC",
        -10,
        "the step would produce a non-finite or overflowing value: state unchanged, safe torque returned",
    ),
    (
        "ANNSYM_ERR_STATE",
        -11,
        "a state entry is not finite, or a column sum of squares kept with W or V is not that of the weights",
    ),
    ("ANNSYM_ERR_STATE_PHI", -12, "the estimate phi_hat is outside [phi_lo, phi_hi] (eq. 28)"),
    ("ANNSYM_ERR_STATE_TRACE", -13, "a weighted trace exceeds its bound W_m or V_m beyond ANNSYM_TRACE_RTOL (eq. 29)"),
    (
        "ANNSYM_ERR_LIMIT",
        -14,
        f"an actuator limit is invalid: tau_max, dtau_max must be {RULES['limit']}, anti_windup {RULES['unit']}",
    ),
)

#: log columns of the example, group -> what the harness prints (checked against log_columns)
LOG_GROUPS = ("t", "x", "xd", "e1", "q", "qd", "tau", "e2", "phi_hat", "sat")
LOG_SCALARS = ("e1_norm", "e2_norm", "W_norm", "V_norm", "trace_W", "trace_V")

#: per variant: rewrite CasADi's unrolled stages for direct input/output access
#: (codegen.direct_io; annsym_step always passes every argument, outputs never overlap
#: inputs).
DIRECT_IO = {"speed": True, "size": True}

#: the paper's scenario run by the example (SPEC §2–3, §6)
SCENARIO = {"duration": 10.0, "log_period": 1e-3, "disturbance_gain": 1.0, "n_sub": 1}

REAL_SIZE = {"double": 8, "float": 4}


def log_period(rate: float) -> float:
    """The example's default log period [s]: SCENARIO's, rounded to a whole number of samples
    at ``rate`` [Hz] (at least one; 1 ms at the paper's 4 kHz; a derived rate such as 4.5 kHz
    would otherwise make the example refuse its own defaults)."""
    return max(1, round(SCENARIO["log_period"] * rate)) / rate


#: Smallest dls_threshold and dls_damping annsym_step accepts, per precision: 16 √ε. The
#: normalised manipulability w of the singularity policy is computed from det(ĴĴᵀ) with a
#: rounding error of about √ε (a singular Ĵ gives w ≈ 1e-8 in double, 3e-4 in float): a
#: threshold below that lets a singular Ĵ through to the exact solve of (15), which then
#: divides by zero. A damping below it makes μ⁴ underflow in the damped solve (float).
DLS_MIN = {
    prec: 16 * float(np.sqrt(np.finfo(dtype).eps)) for prec, dtype in (("double", np.float64), ("float", np.float32))
}
INT_SIZE = 4


class GenerationError(RuntimeError):
    """The registry or layout does not have the shape the templates are written for."""


# --- formatting ---------------------------------------------------------------------------
def c_real(value: float, precision: str) -> str:
    """C literal of ``value`` as ``annsym_real`` (exactly rounded for float); +inf (no
    actuator limit) as C99's ``HUGE_VAL`` / ``HUGE_VALF`` of <math.h>."""
    text = repr(float(value))
    if value == np.inf:
        return "HUGE_VALF" if precision == "float" else "HUGE_VAL"
    if not np.isfinite(value):
        raise GenerationError(f"non-finite constant {value}")
    if "." not in text and "e" not in text:
        text += ".0"
    return float_literal(text) if precision == "float" else text


def _banner(style: str, command: str) -> str:
    text = f"generated — do not edit. Regenerate with: {command}"
    note = f"(annsym {annsym.__version__} code generator, CasADi {ca.__version__}; see manifest.json)"
    if style == "c":
        return f"/* {text}\n * {note} */\n"
    if style == "hash":
        return f"# {text}\n# {note}\n"
    if style == "md":
        return f"<!-- {text}\n     {note} -->\n"
    raise ValueError(style)


# --- context --------------------------------------------------------------------------
def _port(port: Port, sizes: dict[str, int]) -> dict[str, Any]:
    rows, cols = port.shape(sizes)
    return {
        "name": port.name,
        "rows": rows,
        "cols": cols,
        "numel": rows * cols,
        # declared 1×1, not sized by n, m, p: a robot with p = 1 (one uncertain length) keeps
        # phi_lo[1] an array, as the code that indexes it expects
        "scalar": port.rows == 1 and port.cols == 1,
        "doc": port.doc,
    }


def _check_layout(step: ca.Function, sizes: dict[str, int]) -> None:
    ports = MEASUREMENT_INPUTS + STATE_PORTS + MEMORY_PORTS + param_inputs(sizes)
    want_in = [p.name for p in ports] + [SAMPLE_PERIOD.name]
    if step.name_in() != want_in:
        raise GenerationError(f"controller_step inputs {step.name_in()} differ from annsym.layout {want_in}")
    outs = step.name_out()
    for port in STATE_PORTS + MEMORY_PORTS:
        if f"{port.name}_next" not in outs:
            raise GenerationError(f"controller_step has no output {port.name}_next")
    if "tau" not in outs:
        raise GenerationError("controller_step has no output tau")
    missing = set(PARAM_RULES) ^ {p.name for p in PARAM_INPUTS}
    if missing:
        raise GenerationError(f"PARAM_RULES and annsym.layout.PARAM_INPUTS differ in {sorted(missing)}")


def _log_layout(n: int, m: int, p: int) -> list[dict[str, Any]]:
    """The log columns grouped as the example prints them, checked against log_columns."""
    cols = log_columns(n, m, p)
    groups: list[dict[str, Any]] = []
    k = 0
    for name in LOG_GROUPS + LOG_SCALARS:
        count = sum(1 for c in cols if c == name or (c.rsplit("_", 1)[0] == name and c.rsplit("_", 1)[1].isdigit()))
        names = cols[k : k + count]
        if count == 0 or any(not (c == name or c.startswith(name + "_")) for c in names):
            raise GenerationError(f"log_columns changed near {name!r}: {cols}")
        groups.append({"name": name, "count": count, "columns": names})
        k += count
    if k != len(cols):
        raise GenerationError(f"log_columns has columns the example does not print: {cols[k:]}")
    return groups


def _sizeof_state(counts: dict[str, int], precision: str) -> dict[str, int]:
    """Bytes of annsym_state (the layout of annsym.h: the adaptive state, the column sums of
    squares of Ŵ1 and V̂1 kept with it, the signals of the last sample, then the magic number),
    padded to the alignment of annsym_real as C compilers do; checked against sizeof by the
    tests."""
    r = REAL_SIZE[precision]
    raw = r * (counts["buffer"] + counts["cache"]) + INT_SIZE
    align = max(r, INT_SIZE)
    state = -(-raw // align) * align
    return {
        "state": state,
        "adaptive": r * counts["adaptive"],
        "cache": r * counts["cache"],
        "signals": r * (counts["buffer"] - counts["adaptive"]),
    }


def _controller_export(scenario: Scenario, variant: str, precision: str, banner: str) -> tuple[str, str]:
    reg = registry(scenario, variant)
    return casadi_export.export(
        {name: f for name, f in reg.stages.items()},
        "annsym_controller_casadi",
        precision,
        f"annsym_ctl_{variant}_{precision}",
        banner,
        direct=DIRECT_IO[variant],
    )


def _kernels_export(scenario: Scenario, variant: str, precision: str, banner: str) -> str:
    reg = registry(scenario, variant)
    if set(reg.kernels) != set(KERNEL_NAMES):
        raise GenerationError(f"registry kernels {sorted(reg.kernels)} are not {sorted(KERNEL_NAMES)}")
    kernels = {KERNEL_NAMES[name]: f for name, f in reg.kernels.items()}
    return casadi_export.inline_kernels(kernels, precision, banner, "ANNSYM_KERNELS_H")


#: where annsym_step finds each stage input that is not a stage output (C expressions)
def _sources(base: dict[str, Any]) -> dict[str, str]:
    src = {p["name"]: f"in->{p['name']}" for p in base["ports"]["measurement"]}
    src |= {p["name"]: f"s->{p['name']}" for p in base["ports"]["state"] + base["ports"]["memory"]}
    src |= {p["name"]: (f"&p->{p['name']}" if p["scalar"] else f"p->{p['name']}") for p in base["ports"]["params"]}
    src[base["ports"]["sample_period"]["name"]] = f"&p->{base['ports']['sample_period']['name']}"
    return src


#: stage outputs that annsym_step checks (finite) before it commits anything, in the order
#: of its scratch array. The vectors follow unchecked: each is covered by a checked norm
#: (beta_W, w_W by outer_W; beta_V = u, w_V by outer_V), see ctl_finish.
CHECKED = (
    "tau",
    "tau_cmd",
    "sat_next",
    "e1",
    "e2",
    "damped",
    "phi_hat_next",
    "alpha_W",
    "trace_W",
    "mag_W",
    "L_W",
    "outer_W",
    "alpha_V",
    "trace_V",
    "mag_V",
    "L_V",
    "outer_V",
)
#: the unchecked vectors of the scratch array, after CHECKED
UNCHECKED = ("beta_W", "w_W", "w_V", "zbar", "a", "sigma", "acc", "u", "e2_update")


def _stage_plan(scenario: Scenario, variant: str, base: dict[str, Any], texts_h: str) -> dict[str, Any]:
    """The calls of annsym_step: per exported stage its C name, the C expression of every
    input and the scratch slot of every output; the scratch array layout; work sizes."""
    reg = registry(scenario, variant)
    sizes = {}
    for f in reg.stages.values():
        for k in range(f.n_out()):
            sizes[f.name_out(k)] = int(f.numel_out(k))
    sz = base["sizes"]
    # filled by annsym_step's own loops: a = V zbar, L_V, the pass over W (acc, w_W, u = beta_V)
    kernels = reg.kernels
    sizes |= {"a": sz["N_h"], "L_W": 1, "L_V": 1, "u": sz["N_h"], "w_W": sz["N_h"] + 1, "sigma": sz["N_h"]}
    sizes["acc"] = int(kernels["ctl_column"].numel_in(0))
    order = [*CHECKED, *UNCHECKED]
    if set(order) != set(sizes):
        raise GenerationError(f"stage outputs {sorted(sizes)} differ from annsym_step's scratch {sorted(order)}")
    slots, offset = {}, 0
    for name in order:
        slots[name] = {"name": name, "offset": offset, "numel": sizes[name]}
        offset += sizes[name]
    src = _sources(base)
    calls = []
    for name, f in reg.stages.items():
        args = []
        for k in range(f.n_in()):
            arg = f.name_in(k)
            if arg in slots and arg in src:
                raise GenerationError(f"{name}: input {arg} is both a stage output and an input of annsym_step")
            if arg in slots:
                args.append(f"x + {slots[arg]['offset']}")
            elif arg in src:
                args.append(src[arg])
            else:
                raise GenerationError(f"{name}: input {arg} has no source in annsym_step")
        res = [f"x + {slots[f.name_out(k)]['offset']}" for k in range(f.n_out())]
        calls.append(
            {
                "name": name,
                "c_name": f"annsym_{name}",
                "args": args,
                "res": res,
                "work": casadi_export.work_sizes(texts_h, f"annsym_{name}"),
            }
        )
    work = {key: max([c["work"][key] for c in calls]) for key in ("sz_arg", "sz_res", "sz_iw", "sz_w")}
    return {
        "calls": calls,
        "slots": slots,
        "scratch": offset,
        "checked": sum(sizes[n] for n in CHECKED),
        "work": work,
    }


def _build_context(
    scenario: Scenario, variant: str, precision: str, base: dict[str, Any], texts: dict[str, str]
) -> dict[str, Any]:
    """The dict of one build; its CasADi texts are put into ``texts`` (relative path -> text)."""
    if variant not in VARIANTS:
        raise ValueError(f"variant must be one of {VARIANTS}, got {variant!r}")
    if precision not in PRECISIONS:
        raise ValueError(f"precision must be one of {PRECISIONS}, got {precision!r}")
    reg = registry(scenario, variant)
    step = reg.controller["controller_step"]
    _check_layout(step, base["sizes"])
    outputs = []
    for k, name in enumerate(step.name_out()):
        field = name[: -len("_next")] if name.endswith("_next") else name
        outputs.append({"name": name, "field": field, "numel": int(step.numel_out(k)), "state": name.endswith("_next")})
    state_fields = [o["field"] for o in outputs if o["state"]]
    if state_fields != [p.name for p in STATE_PORTS + MEMORY_PORTS]:
        raise GenerationError(f"controller_step state outputs {state_fields} out of the layout's order")
    name = f"{variant}_{precision}"
    banner = _banner("c", base["command"])
    c_text, h_text = _controller_export(scenario, variant, precision, banner)
    texts[f"{name}/annsym_controller_casadi.c"] = c_text
    texts[f"{name}/annsym_controller_casadi.h"] = h_text
    texts[f"{name}/annsym_kernels.h"] = _kernels_export(scenario, variant, precision, banner)
    plan = _stage_plan(scenario, variant, base, h_text)
    work = plan["work"]
    adaptive = sum(p["numel"] for p in base["ports"]["state"] + base["ports"]["memory"])
    checked = sum(p["numel"] for p in base["ports"]["params"]) + 1
    cache = base["sizes"]["N_h"] + 1 + base["sizes"]["N_z"]  # colsq_W, colsq_V
    counts = {"adaptive": adaptive, "buffer": sum(o["numel"] for o in outputs), "cache": cache}
    r = REAL_SIZE[precision]
    stack = {
        "scratch": r * plan["scratch"],
        "work_w": r * work["sz_w"],
        "work_iw": INT_SIZE * work["sz_iw"],
        "pointers_host": 8 * (work["sz_arg"] + work["sz_res"]),
    }
    return {
        "name": name,
        "variant": variant,
        "precision": precision,
        "real": casadi_export.REAL_TYPES[precision],
        "casadi_options": casadi_export.options(precision, f"annsym_ctl_{name}"),
        "direct_io": DIRECT_IO[variant],
        "graph": "SX stages; loops unrolled and blocked" if variant == "speed" else "SX stages; compact loops",
        "stages": plan,
        "outputs": outputs,
        "work": work,
        "trace_rtol": TRACE_RTOL[precision],
        "dls_min": DLS_MIN[precision],
        "memory": _sizeof_state(counts, precision),
        "params_checked": checked,
        "stack": stack,
        "params_bytes": _sizeof_params(base, precision),
        "files": list(BUILD_FILES),
    }


def _sizeof_params(base: dict[str, Any], precision: str) -> int:
    """Bytes of annsym_params: the runtime parameters, Ts and phi0, then two pointers (8 B
    on a 64-bit host, 4 B on a 32-bit MCU: the host figure is given)."""
    r = REAL_SIZE[precision]
    reals = sum(p["numel"] for p in base["ports"]["params"]) + 1 + base["sizes"]["p"]
    raw = -(-(reals * r) // 8) * 8
    return raw + 2 * 8


def context(
    builds: Sequence[tuple[str, str]] = TREE_BUILDS,
    command: str = COMMAND,
    texts: dict[str, str] | None = None,
    host: bool = True,
    scenario: Scenario | None = None,
) -> dict[str, Any]:
    """The one plain dict of the generation of ``scenario`` (None: the paper's; JSON-serialisable,
    keys sorted on output).

    The CasADi C texts it is derived from (work sizes are read from them) are put into
    ``texts`` (relative path -> text) when given; ``host``: include the host harness.
    """
    texts = {} if texts is None else texts
    scenario = scenario if scenario is not None else Scenario()
    params = scenario.params
    reg = registry(scenario, "speed")
    desc = reg.robot.description
    sizes = dict(reg.sizes)
    vec = scenario.runtime_vectors()
    init = params.initial_state(desc)
    base: dict[str, Any] = {
        "_banner": f"generated — do not edit. Regenerate with: {command}",
        "command": command,
        "generator": {
            "annsym": annsym.__version__,
            "casadi": ca.__version__,
            "casadi_base_options": dict(casadi_export.BASE_OPTIONS),
            "float_rewrite": "codegen.float32: literals -> nearest float + suffix f; <math.h> calls -> float versions",
        },
        "robot": {"name": desc.name, "phi_true": [float(v) for v in desc.phi_true], "reference": desc.reference},
        "sizes": sizes,
        "ports": {
            "measurement": [_port(p, sizes) for p in MEASUREMENT_INPUTS],
            "state": [_port(p, sizes) for p in STATE_PORTS],
            "memory": [_port(p, sizes) for p in MEMORY_PORTS],
            "params": [
                {**_port(p, sizes), "rule": PARAM_RULES[p.name][0], "error": PARAM_RULES[p.name][1]}
                for p in param_inputs(sizes)
            ],
            "sample_period": _port(SAMPLE_PERIOD, sizes),
        },
        "defaults": {
            "params": {k: [float(x) for x in np.ravel(v)] for k, v in vec.items()},
            "phi0": [float(x) for x in init["phi_hat"]],
            "sample_rate": float(params.sample_rate),
            "Ts": 1.0 / float(params.sample_rate),
            "init": params.init,
        },
        "errors": [{"name": n, "value": v, "message": msg} for n, v, msg in ERRORS],
        "scenario": dict(SCENARIO)
        | {
            "log_period": log_period(float(params.sample_rate)),
            "q0": list(scenario.q0),
            "disturbance_gain": scenario.disturbance_gain,
            "description": scenario.description,
        },
        "log": _log_layout(sizes["n"], sizes["m"], sizes["p"]),
        "log_columns": log_columns(sizes["n"], sizes["m"], sizes["p"]),
        "sensing_columns": sensing_columns(sizes["n"], sizes["m"]),
    }
    base["builds"] = [_build_context(scenario, v, p, base, texts) for v, p in builds]
    if host:
        base["host"] = _host_context(reg, scenario, _banner("c", command), texts)
    return base


def _host_context(reg: Any, scenario: Scenario, banner: str, texts: dict[str, str]) -> dict[str, Any]:
    plant = _host_functions(reg)
    _check_host(plant)
    model = {k: f for k, f in reg.model.items() if k != "fk"}
    plant_c, plant_h = casadi_export.export(plant, "annsym_plant_casadi", "double", "annsym_host_plant", banner)
    model_c, model_h = casadi_export.export(model, "annsym_model_casadi", "double", "annsym_host_model", banner)
    texts.update(
        {
            f"{HOST_DIR}/annsym_plant_casadi.c": plant_c,
            f"{HOST_DIR}/annsym_plant_casadi.h": plant_h,
            f"{HOST_DIR}/annsym_model_casadi.c": model_c,
            f"{HOST_DIR}/annsym_model_casadi.h": model_h,
        }
    )
    return {
        "dir": HOST_DIR,
        "plant_functions": {k: casadi_export.work_sizes(plant_h, f"annsym_{k}") for k in plant},
        "model_functions": sorted(model),
        "plant_prefix": "annsym_host_plant",
        "model_prefix": "annsym_host_model",
        "trajectory": scenario.trajectory_name,
        "files": [
            "annsym_plant.h",
            "annsym_plant.c",
            "annsym_plant_casadi.c",
            "annsym_plant_casadi.h",
            "annsym_model_casadi.c",
            "annsym_model_casadi.h",
            "annsym_example.c",
        ],
    }


#: the signatures annsym_plant.c.j2 is written for
HOST_SIGNATURES = {
    "plant_step": (["t", "q", "qd", "tau", "gain", "h"], ["q_next", "qd_next"]),
    "disturbance": (["t"], ["tau_ed"]),
    "fk": (["q", "phi"], ["x"]),
    "trajectory": (["t"], ["xd", "xd_dot", "xd_ddot"]),
}


def _check_host(functions: dict[str, ca.Function]) -> None:
    for key, (ins, outs) in HOST_SIGNATURES.items():
        f = functions[key]
        if f.name_in() != ins or f.name_out() != outs:
            raise GenerationError(f"{key}: signature {f.name_in()} -> {f.name_out()} is not {ins} -> {outs}")


def _host_functions(reg: Any) -> dict[str, ca.Function]:
    """What the closed-loop example needs: the registry's plant group, the measurement
    x = fk(q, φ_J) and the scenario's trajectory."""
    return {**reg.plant, "fk": reg.model["fk"], **reg.reference}


# --- rendering ------------------------------------------------------------------------
def _environment() -> jinja2.Environment:
    env = jinja2.Environment(
        loader=jinja2.FileSystemLoader(str(TEMPLATES)),
        undefined=jinja2.StrictUndefined,
        keep_trailing_newline=True,
        trim_blocks=True,
        lstrip_blocks=True,
        autoescape=False,  # noqa: S701 (C and Markdown, not HTML)
        extensions=["jinja2.ext.do"],
    )
    env.filters["creal"] = c_real
    env.globals["fp_contract_off"] = casadi_export.FP_CONTRACT_OFF
    env.filters["cstr"] = lambda s: json.dumps(s, ensure_ascii=True)
    return env


def _render(env: jinja2.Environment, template: str, ctx: dict[str, Any], **extra: Any) -> str:
    return env.get_template(template).render(ctx=ctx, **extra)


def _hash_files(files: dict[str, str]) -> tuple[dict[str, str], str]:
    hashes = {path: hashlib.sha256(text.encode()).hexdigest() for path, text in sorted(files.items())}
    total = hashlib.sha256("".join(f"{h}  {p}\n" for p, h in hashes.items()).encode()).hexdigest()
    return hashes, total


def _manifest_text(data: dict[str, Any]) -> str:
    return strict_json.dumps(data, ensure_ascii=False)


def _build_files(
    env: jinja2.Environment, ctx: dict[str, Any], build: dict[str, Any], texts: dict[str, str]
) -> dict[str, str]:
    banner = _banner("c", ctx["command"])
    name = build["name"]
    return {
        "annsym.h": _render(env, "annsym.h.j2", ctx, build=build, banner=banner),
        "annsym.c": _render(env, "annsym.c.j2", ctx, build=build, banner=banner),
        "annsym_controller_casadi.c": texts[f"{name}/annsym_controller_casadi.c"],
        "annsym_controller_casadi.h": texts[f"{name}/annsym_controller_casadi.h"],
        "annsym_kernels.h": texts[f"{name}/annsym_kernels.h"],
    }


def _host_files(env: jinja2.Environment, ctx: dict[str, Any], texts: dict[str, str]) -> dict[str, str]:
    banner = _banner("c", ctx["command"])
    files = {
        "annsym_plant.h": _render(env, "annsym_plant.h.j2", ctx, banner=banner),
        "annsym_plant.c": _render(env, "annsym_plant.c.j2", ctx, banner=banner),
        "annsym_example.c": _render(env, "annsym_example.c.j2", ctx, banner=banner),
    }
    for rel in ctx["host"]["files"]:
        if rel not in files:
            files[rel] = texts[f"{HOST_DIR}/{rel}"]
    return {rel: files[rel] for rel in ctx["host"]["files"]}


def _write(folder: outdir.OutputFolder, files: dict[str, str], manifest: dict[str, Any]) -> None:
    """Write ``files`` (relative path -> text) and the manifest into the output folder
    ``folder`` (:mod:`codegen.outdir`'s rules: marked, never another's folder); remove the
    files that an earlier generation listed in its marker and this one no longer writes."""
    written = [*files, "manifest.json"]
    for rel in written:  # every path checked (no link on its way) before anything is written
        folder.check_target(rel)
    folder.begin(written)
    for rel, text in files.items():
        folder.write_text(rel, text)
    folder.write_text("manifest.json", _manifest_text(manifest))
    folder.finish(written)


def generate(
    out_dir: Path | str,
    precision: str = "double",
    variant: str = "speed",
    command: str | None = None,
    scenario: Scenario | None = None,
    *,
    force: bool = False,
) -> dict[str, Any]:
    """Write one self-contained controller build (C API + CasADi ``controller_step``) into
    ``out_dir``; returns its manifest (also written as ``out_dir/manifest.json``).

    ``precision`` "double" or "float" (float: single-precision arithmetic only);
    ``variant`` "speed" (unrolled SX) or "size" (MX with loops). ``out_dir`` must be new, empty
    or written by annsym (:mod:`codegen.outdir`); ``force``: write into another folder too,
    leaving its other files alone.
    """
    cmd = command or f"{COMMAND} --precision {precision} --variant {variant}"
    folder = outdir.claim(out_dir, cmd, force=force)  # refused before the work, not after
    texts: dict[str, str] = {}
    ctx = context([(variant, precision)], cmd, texts, host=False, scenario=scenario)
    build = ctx["builds"][0]
    files = _build_files(_environment(), ctx, build, texts)
    hashes, total = _hash_files(files)
    manifest = {**{k: v for k, v in ctx.items() if k != "builds"}, "build": build}
    manifest.update({"files": hashes, "content_hash": total})
    _write(folder, files, manifest)
    return manifest


def generate_tree(
    out_dir: Path | str = DEFAULT_OUT,
    builds: Iterable[tuple[str, str]] = TREE_BUILDS,
    command: str = COMMAND,
    scenario: Scenario | None = None,
    *,
    force: bool = False,
) -> dict[str, Any]:
    """Write the whole tree of ``scenario`` (None: the paper's; every build in ``builds``,
    ``host/``, build files, README and manifest) into ``out_dir``; returns the manifest dict.
    ``out_dir`` must be new, empty or written by annsym (:mod:`codegen.outdir`); ``force``:
    write into another folder too, leaving its other files alone."""
    folder = outdir.claim(out_dir, command, force=force)  # refused before the work, not after
    texts: dict[str, str] = {}
    ctx = context(tuple(builds), command, texts, scenario=scenario)
    env = _environment()
    files: dict[str, str] = {}
    for build in ctx["builds"]:
        for rel, text in _build_files(env, ctx, build, texts).items():
            files[f"{build['name']}/{rel}"] = text
    for rel, text in _host_files(env, ctx, texts).items():
        files[f"{HOST_DIR}/{rel}"] = text
    files["Makefile"] = _render(env, "Makefile.j2", ctx, banner=_banner("hash", command))
    files["CMakeLists.txt"] = _render(env, "CMakeLists.txt.j2", ctx, banner=_banner("hash", command))
    files[".gitignore"] = _render(env, "gitignore.j2", ctx, banner=_banner("hash", command))
    files["README.md"] = _render(env, "README.md.j2", ctx, banner=_banner("md", command))
    hashes, total = _hash_files(files)
    manifest = {**ctx, "files": hashes, "content_hash": total}
    _write(folder, files, manifest)
    return manifest


__all__ = [
    "COMMAND",
    "DEFAULT_OUT",
    "ERRORS",
    "PRECISIONS",
    "TREE_BUILDS",
    "GenerationError",
    "c_real",
    "context",
    "generate",
    "generate_all",
    "generate_tree",
]

#: the whole tree (alias used by the main job)
generate_all = generate_tree
