"""True single precision for CasADi's C output.

``CodeGenerator(..., {"casadi_real": "float"})`` only changes the type of the variables:
the code still contains double literals (``1.0000000000000001e-01``) and calls the double
functions of ``<math.h>`` (``exp``, ``tanh``, ``sqrt``, ``fmax``, …), so every such
expression is evaluated in double and converted back. On an FPU that is single precision
only (Cortex-M4F) that is software-emulated double arithmetic.

:func:`to_single_precision` rewrites the C text token by token (comments, string and
character literals and preprocessor lines other than ``#define`` bodies are left alone):

- every floating literal becomes the nearest ``float`` written with the suffix ``f``
  (the value is rounded once, double → float, exactly as the compiler would round the
  double constant when assigning it to a ``float``);
- every call of a double function of ``<math.h>`` becomes the call of its ``float``
  counterpart (``exp(`` → ``expf(``, …);
- the keyword ``double`` is rejected: CasADi must not have emitted any (a ``casadi_to_double``
  helper, if present, is redefined to ``float``).

The result is checked by the tests with ``-Wdouble-promotion -Wfloat-conversion`` and by the
undefined symbols of the object (``nm -u``).
"""

from __future__ import annotations

import re

import numpy as np

#: double function of <math.h> -> its float counterpart (C99 7.12)
MATH_FUNCTIONS: dict[str, str] = {
    name: name + "f"
    for name in (
        "acos asin atan atan2 cos sin tan acosh asinh atanh cosh sinh tanh exp exp2 expm1 log log10 "
        "log1p log2 logb pow sqrt cbrt hypot erf erfc lgamma tgamma fabs fmax fmin fmod fdim fma "
        "floor ceil round trunc nearbyint rint lrint llrint lround llround copysign remainder "
        "remquo frexp ldexp modf scalbn scalbln ilogb nextafter"
    ).split()
}

_TOKEN = re.compile(
    r"""
    (?P<comment>/\*.*?\*/|//[^\n]*)
  | (?P<string>"(?:\\.|[^"\\\n])*"|'(?:\\.|[^'\\\n])*')
  | (?P<number>(?:\d+\.\d*|\.\d+)(?:[eE][+-]?\d+)?[fFlL]?|\d+[eE][+-]?\d+[fFlL]?|0[xX][0-9a-fA-F]+[uUlL]*|\d+[uUlL]*)
  | (?P<ident>[A-Za-z_]\w*)
  | (?P<other>.)
    """,
    re.VERBOSE | re.DOTALL,
)


class Float32Error(ValueError):
    """The C text cannot be made single precision (a literal out of float range, a
    ``double`` left in the code)."""


def float_literal(text: str) -> str:
    """The C ``float`` literal nearest to the decimal floating literal ``text``.

    ``"1.0000000000000001e-01"`` → ``"0.1f"``; ``"3."`` → ``"3.0f"``. The shortest
    decimal that reads back as the same float is written (numpy's ``float32`` repr).
    """
    value = float(text.rstrip("fFlL"))
    with np.errstate(over="ignore"):
        single = np.float32(value)
    if not np.isfinite(single) or (value != 0.0 and single == 0.0):
        raise Float32Error(f"literal {text} is outside the range of float")
    out = np.format_float_positional(single, unique=True, trim="0")
    if "e" in out or len(out) > 16:
        out = np.format_float_scientific(single, unique=True, trim="0")
    if "." not in out and "e" not in out:
        out += ".0"
    out = out.replace(".e", ".0e")
    if out.endswith("."):
        out += "0"
    return out + "f"


def to_single_precision(code: str) -> str:
    """``code`` (C text of CasADi with ``casadi_real`` = float) in float arithmetic only."""
    out: list[str] = []
    tokens = list(_TOKEN.finditer(code))
    for k, tok in enumerate(tokens):
        kind, text = tok.lastgroup, tok.group()
        if kind == "number" and ("." in text or ("e" in text.lower() and not text.lower().startswith("0x"))):
            out.append(float_literal(text))
        elif kind == "ident" and text in MATH_FUNCTIONS and _next_significant(tokens, k) == "(":
            out.append(MATH_FUNCTIONS[text])
        elif kind == "ident" and text == "double":
            out.append(_replace_double(code, tok.start()))
        else:
            out.append(text)
    return "".join(out)


def _next_significant(tokens: list[re.Match[str]], k: int) -> str:
    for tok in tokens[k + 1 :]:
        if tok.lastgroup == "other" and tok.group().isspace():
            continue
        return tok.group()
    return ""


def _replace_double(code: str, pos: int) -> str:
    """``double`` is only acceptable in CasADi's ``casadi_to_double`` conversion macro."""
    line_start = code.rfind("\n", 0, pos) + 1
    line = code[line_start : code.find("\n", pos)]
    if line.lstrip().startswith("#define casadi_to_double"):
        return "float"
    raise Float32Error(f"'double' in generated code: {line.strip()!r}")


__all__ = ["MATH_FUNCTIONS", "Float32Error", "float_literal", "to_single_precision"]
