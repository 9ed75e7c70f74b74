"""C text of a set of ``casadi.Function``s from ``casadi.CodeGenerator``, made project-ready.

One job: turn Functions into a ``(c_text, h_text)`` pair with

- exported names ``annsym_<name>`` (the Functions are rebuilt under that name: for SX
  graphs by re-evaluating the expression graph, for MX graphs by an always-inlined call,
  so the algorithm is the same), with dense outputs;
- CasADi's options fixed here (``casadi_int`` = int, static helper functions, no DLL
  export macros, the internal-symbol prefix ``prefix``);
- in single precision, float arithmetic only (:mod:`codegen.float32`);
- warnings of CasADi's own output (unused parameters of its ABI functions, unused static
  helpers) silenced inside that file only, so that the project's flags stay strict.
"""

from __future__ import annotations

import re
import tempfile
from collections.abc import Mapping
from pathlib import Path

import casadi as ca

from codegen.direct_io import direct_io
from codegen.float32 import to_single_precision

#: CasADi CodeGenerator options used for every file (``casadi_real`` and ``prefix`` are
#: added per file). ``static_aux``: helper functions (casadi_copy, casadi_fmax, …) get
#: internal linkage; ``with_export`` off: no visibility macros; ``verbose`` off: no
#: comments with the expression of each output.
BASE_OPTIONS: dict[str, object] = {
    "casadi_int": "int",
    "static_aux": True,
    "with_header": True,
    "with_export": False,
    "verbose": False,
    "indent": 2,
}

#: real type -> C type name
REAL_TYPES = {"double": "double", "float": "float"}

#: silences, inside CasADi's output only, what its ABI functions trip under -Wextra
CASADI_DIAGNOSTICS = """\
#if defined(__clang__)
#pragma clang diagnostic ignored "-Wunused-parameter"
#pragma clang diagnostic ignored "-Wunused-function"
#elif defined(__GNUC__)
#pragma GCC diagnostic ignored "-Wunused-parameter"
#pragma GCC diagnostic ignored "-Wunused-function"
#endif
"""


def renamed(f: ca.Function, name: str) -> ca.Function:
    """``f`` under the new ``name``, with the same inputs, outputs and algorithm.

    Outputs are made dense: a structural zero (e.g. the acceleration of a straight line,
    two entries of the PUMA Jacobian) is then written as 0 by the C code instead of being
    left untouched in the caller's array. Inputs must be dense already.
    """
    for k in range(f.n_in()):
        if not f.sparsity_in(k).is_dense():
            raise ValueError(f"{f.name()}: input {f.name_in(k)} is sparse; the C API passes dense arrays")
    if f.is_a("SXFunction"):
        ins = f.sx_in()
        outs = f.call(ins)
    else:
        ins = f.mx_in()
        outs = f.call(ins, True, False)  # always inline: the same MX graph, one function
    return ca.Function(name, ins, [ca.densify(o) for o in outs], f.name_in(), f.name_out())


def options(precision: str, prefix: str) -> dict[str, object]:
    """The CodeGenerator options of one file."""
    if precision not in REAL_TYPES:
        raise ValueError(f"precision must be one of {tuple(REAL_TYPES)}, got {precision!r}")
    return {**BASE_OPTIONS, "casadi_real": REAL_TYPES[precision], "prefix": prefix}


def export(
    functions: Mapping[str, ca.Function],
    file_stem: str,
    precision: str,
    prefix: str,
    banner: str,
    direct: bool = False,
) -> tuple[str, str]:
    """C source and header text for ``functions`` (exported as ``annsym_<key>``).

    ``file_stem``: the base name of the pair (the .c includes nothing of it; the stem only
    names CasADi's internal output); ``prefix``: CasADi's prefix of internal symbols (must
    differ between files linked together); ``banner``: the comment put first in both;
    ``direct``: rewrite the unrolled bodies for direct input/output access
    (:mod:`codegen.direct_io`; every argument must then be non-NULL).
    """
    cg = ca.CodeGenerator(file_stem, options(precision, prefix))
    for key, f in functions.items():
        cg.add(renamed(f, f"annsym_{key}"))
    with tempfile.TemporaryDirectory() as tmp:
        cg.generate(str(Path(tmp)) + "/")
        c_text = (Path(tmp) / f"{file_stem}.c").read_text()
        h_text = (Path(tmp) / f"{file_stem}.h").read_text()
    if direct:
        c_text = direct_io(c_text)
    if precision == "float":
        c_text, h_text = to_single_precision(c_text), to_single_precision(h_text)
    return banner + CASADI_DIAGNOSTICS + c_text, banner + h_text


def work_sizes(h_text: str, name: str) -> dict[str, int]:
    """``sz_arg``, ``sz_res``, ``sz_iw``, ``sz_w`` that the generated C of ``name`` needs,
    read from the header's ``<name>_SZ_*`` macros.

    These are what the code uses, not ``Function.sz_w()``: CasADi's SX code keeps its
    temporaries in local variables (``SZ_W`` = 0) and its MX code needs fewer entries than
    the virtual machine reports.
    """
    sizes = {}
    for key in ("ARG", "RES", "IW", "W"):
        match = re.search(rf"^#define {re.escape(name)}_SZ_{key} (\d+)$", h_text, re.MULTILINE)
        if match is None:
            raise ValueError(f"no {name}_SZ_{key} in the generated header")
        sizes[f"sz_{key.lower()}"] = int(match.group(1))
    return sizes


__all__ = ["BASE_OPTIONS", "export", "options", "renamed", "work_sizes"]
