"""Is a float build really single precision? The runtime symbols that give double away.

On the Cortex-M4F (single-precision FPU only) every double operation is a call into the
run-time library: the ARM EABI helpers ``__aeabi_d*`` (``dadd``, ``dmul``, ``ddiv``,
``dcmp*``, conversions ``f2d``/``d2f``/``i2d``/…) or the generic libgcc names
(``__adddf3``, ``__extendsfdf2``, …), and the double functions of ``<math.h>`` (``exp``,
``tanh``, ``sqrt``, …). A float ``libannsym.a`` must need none of them (``nm -u``).

:func:`double_precision_calls` says where each one comes from: the caller and the source
line, read from GCC's call graph (``-fcallgraph-info``), with the line's text.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

from codegen.embedded.toolchain import CallGraph

#: The double functions of <math.h> (C99 7.12) whose float versions end in "f".
DOUBLE_MATH_FUNCTIONS: frozenset[str] = frozenset(
    (
        "acos asin atan atan2 cos sin tan acosh asinh atanh cosh sinh tanh exp exp2 expm1 log "
        "log10 log1p log2 logb pow sqrt cbrt hypot erf erfc lgamma tgamma fabs fmax fmin fmod "
        "fdim fma floor ceil round trunc nearbyint rint lrint llrint lround llround copysign "
        "remainder remquo frexp ldexp modf scalbn scalbln ilogb nextafter nan"
    ).split()
)

#: EABI double helpers and libgcc's soft-float double routines (suffix "df").
_DOUBLE_HELPER = re.compile(r"^__aeabi_(?:d\w+|[fil]2d|ui2d|ul2d|cdcmp\w*|cdrcmp\w*)$|^__\w*df\d?$|^__\w*df\w*2$")


def is_double_precision(symbol: str) -> bool:
    """Whether ``symbol`` is a double-precision arithmetic helper or <math.h> function."""
    return symbol in DOUBLE_MATH_FUNCTIONS or bool(_DOUBLE_HELPER.match(symbol))


@dataclass(frozen=True)
class DoubleCall:
    """One call of a double-precision symbol: who calls it, where, and the source text."""

    symbol: str
    caller: str
    location: str
    source: str

    def __str__(self) -> str:
        where = f" at {self.location}" if self.location else ""
        text = f": {self.source}" if self.source else ""
        return f"{self.symbol} called from {self.caller}{where}{text}"


def double_precision_calls(
    undefined: set[str] | list[str], ci_files: list[Path], src_dirs: list[Path]
) -> list[DoubleCall]:
    """Every call of an undefined double-precision symbol, from the call graphs ``ci_files``;
    source lines are looked up in ``src_dirs``. A symbol without a recorded caller (GCC
    records implicit conversions without a line) is listed with its calling function only."""
    graph = CallGraph.read(ci_files)
    calls = []
    for symbol in sorted(s for s in undefined if is_double_precision(s)):
        callers = graph.callers_of(symbol) or [("?", "")]
        for caller, location in callers:
            calls.append(DoubleCall(symbol, caller, location, _source_line(location, src_dirs)))
    return calls


def _source_line(location: str, src_dirs: list[Path]) -> str:
    m = re.match(r"(.+):(\d+):\d+$", location)
    if not m:
        return ""
    for d in src_dirs:
        path = d / Path(m.group(1)).name
        if path.exists():
            lines = path.read_text(errors="replace").splitlines()
            k = int(m.group(2)) - 1
            return lines[k].strip()[:160] if 0 <= k < len(lines) else ""
    return ""
