"""Direct input/output access in CasADi's unrolled (SX) C, for callers that pass every
argument.

CasADi's SX code reads each input entry once into a temporary, guarded against a NULL
input (``a7=arg[8]? arg[8][17] : 0;``), and guards each output store
(``if (res[3]!=0) res[3][17]=a9;``). The temporary then lives until its last use; for the
controller that means all 1 143 weights stay live from the network evaluation (start of the
step) to the weight update (end of the step), and the compiler spills and reloads them.

:func:`direct_io` rewrites the body of every SX function of a file so that

- an input entry is read where it is used (``arg[8][17]``), the temporary is gone;
- outputs are stored without the NULL test.

The arithmetic and its order are unchanged (the result is bit-identical). The contract of
the rewritten functions: every ``arg[i]`` and ``res[i]`` is non-NULL and outputs do not
overlap inputs — what ``annsym_step`` guarantees (its outputs go to the scratch buffer).
Bodies that are not in the expected form raise :class:`DirectIOError` instead of being
half rewritten.
"""

from __future__ import annotations

import re

_FUNCTION = re.compile(
    r"(?P<head>static int (?P<name>\w+)\(const casadi_real\*\* arg, casadi_real\*\* res, casadi_int\* iw, "
    r"casadi_real\* w, int mem\) \{\n)(?P<body>.*?)(?P<tail>\n\}\n)",
    re.DOTALL,
)
_DECL = re.compile(r"^\s*casadi_real (a\d+(?:, a\d+)*);$")
_READ = re.compile(r"^\s*(a\d+)=arg\[(\d+)\]\? arg\[\2\]\[(\d+)\] : 0;$")
_ASSIGN = re.compile(r"^(\s*)(a\d+)=(.*);$")
_STORE = re.compile(r"^(\s*)if \(res\[(\d+)\]!=0\) res\[\2\]\[(\d+)\]=(.*);$")
_VAR = re.compile(r"\ba\d+\b")


class DirectIOError(ValueError):
    """An SX function body has a statement this rewrite does not understand."""


def _is_sx_body(body: str) -> bool:
    lines = [ln for ln in body.splitlines() if ln.strip()]
    return bool(lines) and all(
        _DECL.match(ln) or _ASSIGN.match(ln) or _STORE.match(ln) or ln.strip() == "return 0;" for ln in lines
    )


def _rewrite_body(body: str, name: str) -> str:
    lines = body.splitlines()
    current: dict[str, str] = {}  # temporary -> the input entry it holds

    def forward(expr: str) -> str:
        return _VAR.sub(lambda m: current.get(m.group(0), m.group(0)), expr)

    out: list[str] = []
    decls: list[int] = []
    for line in lines:
        if not line.strip():
            continue
        if _DECL.match(line):
            decls.append(len(out))
            out.append(line)
            continue
        read = _READ.match(line)
        if read:
            current[read.group(1)] = f"arg[{read.group(2)}][{read.group(3)}]"
            continue
        store = _STORE.match(line)
        if store:
            indent, k, j, expr = store.groups()
            out.append(f"{indent}res[{k}][{j}]={forward(expr)};")
            continue
        assign = _ASSIGN.match(line)
        if assign:
            indent, var, expr = assign.groups()
            out.append(f"{indent}{var}={forward(expr)};")
            current.pop(var, None)
            continue
        if line.strip() == "return 0;":
            out.append(line)
            continue
        raise DirectIOError(f"{name}: unexpected statement {line.strip()!r}")
    used = {m.group(0) for k, ln in enumerate(out) if k not in decls for m in _VAR.finditer(ln)}
    for k in reversed(decls):
        names = [v for v in _DECL.match(out[k]).group(1).split(", ") if v in used]
        if names:
            out[k] = out[k][: out[k].index("casadi_real")] + "casadi_real " + ", ".join(names) + ";"
        else:
            del out[k]
    return "\n".join(out)


def direct_io(code: str) -> str:
    """``code`` with every SX function body rewritten (see the module docstring); other
    functions (MX bodies with loops, CasADi's metadata functions) are left as they are."""
    count = 0

    def one(match: re.Match[str]) -> str:
        nonlocal count
        body = match.group("body")
        if not _is_sx_body(body):
            return match.group(0)
        count += 1
        return match.group("head") + _rewrite_body(body, match.group("name")) + match.group("tail")

    result = _FUNCTION.sub(one, code)
    if count == 0:
        raise DirectIOError("no SX function body found: CasADi's output format changed?")
    return result


__all__ = ["DirectIOError", "direct_io"]
