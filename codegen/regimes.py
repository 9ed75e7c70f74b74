"""The timing regimes of ``annsym bench``: the situations a control loop can meet that change
what one ``annsym_step`` costs.

- ``nominal``: the scenario's parameters (the paper's: no projection, no damping);
- ``projecting``: bounds W_m, V_m so small (:data:`PROJECTING_BOUNDS`) that both traces of
  (29) are on them after the first samples: the projection of (26)–(27) acts, α ≠ 1;
- ``damped``: ``dls_threshold`` above the largest normalised manipulability (1), so that
  (15) is solved by damped least squares on every step — the path of a near-singular Ĵ;
- ``changing``: a parameter (K2[0]) changes before every step, so that every step validates
  the parameters anew;
- ``all``: the three together.

The host bench driver (``bench_main.c.j2``) and the closed-loop firmware
(``closed_loop_main.c``) both run them; the worst case of a build is the largest count of
one call over all regimes.
"""

from __future__ import annotations

from dataclasses import dataclass

from annsym.params import ControllerParams

#: W_m, V_m of the projecting regime: the traces reach them within the first samples, also
#: where high derived gains (annsym.defaults) keep e2, and so the growth of Ŵ1 and V̂1, small
#: (planar2: 1.4e-4 and 1.8e-9 after 1 ms; it stayed below 1e-2, 1e-3 for 2000 steps)
PROJECTING_BOUNDS = (1e-4, 1e-9)

#: dls_threshold of the damped regime (> 1 ≥ every normalised manipulability)
DAMPED_THRESHOLD = 2.0


@dataclass(frozen=True)
class Regime:
    """A timing regime: parameter overrides of the scenario's parameters and whether a
    parameter changes before every step."""

    name: str
    description: str
    overrides: tuple[tuple[str, float], ...] = ()
    change_params: bool = False

    def params(self, base: ControllerParams) -> ControllerParams:
        """``base`` with this regime's overrides."""
        return base.with_values(**dict(self.overrides)) if self.overrides else base

    def driver_args(self) -> list[str]:
        """The arguments of the host bench driver's ``count`` mode for this regime."""
        return [f"{name}={value!r}" for name, value in self.overrides] + (["change"] if self.change_params else [])


_SMALL = (("W_m", PROJECTING_BOUNDS[0]), ("V_m", PROJECTING_BOUNDS[1]))
_DAMPED = (("dls_threshold", DAMPED_THRESHOLD),)

#: The regimes, in table order.
REGIMES: tuple[Regime, ...] = (
    Regime("nominal", "the scenario's parameters"),
    Regime("projecting", f"W_m, V_m = {PROJECTING_BOUNDS}: both traces on their bounds (29), alpha != 1", _SMALL),
    Regime("damped", f"dls_threshold = {DAMPED_THRESHOLD}: damped least squares on every step", _DAMPED),
    Regime("changing", "K2[0] changed before every step: the parameters validated anew", (), True),
    Regime("all", "projecting, damped and changing together", _SMALL + _DAMPED, True),
)


def regime_table(rows: list[dict], regimes: tuple[Regime, ...] = REGIMES) -> str:
    """Instructions per ``annsym_step`` call by regime, "mean / max", for the rows that have
    ``regimes`` (name -> {"mean", "max"}), and the worst of each; a legend below."""
    rows = [r for r in rows if r.get("regimes")]
    names = [g.name for g in regimes]
    head = ["target", "variant", "precision", *names, "worst"]
    cells = [head]
    for r in rows:
        per = [f"{r['regimes'][n]['mean']:,} / {r['regimes'][n]['max']:,}" for n in names]
        cells.append([str(r["target"]), str(r["variant"]), str(r["precision"]), *per, f"{worst(r):,}"])
    widths = [max(len(row[i]) for row in cells) for i in range(len(head))]
    lines = [
        "  ".join(c.rjust(w) if i >= 3 else c.ljust(w) for i, (c, w) in enumerate(zip(row, widths, strict=True)))
        for row in cells
    ]
    lines.insert(1, "  ".join("-" * w for w in widths))
    legend = [f"  {g.name}: {g.description}" for g in regimes]
    return "\n".join(["instructions per annsym_step call by regime (mean / max):", *lines, *legend])


def worst(row: dict) -> int:
    """The most instructions one call of ``row`` took in any regime."""
    return max(r["max"] for r in row["regimes"].values())
