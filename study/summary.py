"""The study's summary: statistics of every figure of merit (``summary.json``) and a short
markdown report (``summary.md``), from the table alone."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from annsym import strict_json
from study.metrics import FIGURES, UNITS
from study.table import read_table


def summarize(table: Path, info: dict[str, Any]) -> dict[str, Any]:
    """Counts, and per figure: min, 5 %, median, mean, 95 %, max (over the samples that did
    not diverge) and the index of the worst (largest) sample; ``info`` is copied in."""
    header, rows = read_table(table)
    col = {name: k for k, name in enumerate(header)}
    ok = [r for r in rows if r[col["status"]] == "ok"]
    out: dict[str, Any] = dict(info)
    out["samples"] = len(rows)
    out["diverged"] = [int(r[col["index"]]) for r in rows if r[col["status"]] != "ok"]
    out["projection_acted"] = sum(1 for r in ok if float(r[col["projection_acted"]]) > 0)
    stats: dict[str, Any] = {}
    for name in FIGURES:
        values = np.array([float(r[col[name]]) for r in ok])
        finite = values[np.isfinite(values)]
        if not len(finite):
            stats[name] = None
            continue
        worst = ok[int(np.nanargmax(np.where(np.isfinite(values), values, -math.inf)))]
        stats[name] = {
            "unit": UNITS[name],
            "min": float(finite.min()),
            "p05": float(np.percentile(finite, 5)),
            "median": float(np.median(finite)),
            "mean": float(finite.mean()),
            "p95": float(np.percentile(finite, 95)),
            "max": float(finite.max()),
            "worst_index": int(worst[col["index"]]),
        }
    out["figures"] = stats
    return out


def write(out_dir: Path, data: dict[str, Any]) -> None:
    """``summary.json`` (sorted keys) and ``summary.md``."""
    strict_json.write(out_dir / "summary.json", data)
    lines = [
        f"# Study: {data.get('scenario', '')}",
        "",
        f"{data['samples']} samples ({data.get('mode', '')}, set {data.get('set', '')}, seed {data.get('seed', '')}, "
        f"{data.get('duration_s', '')} s each); diverged: {len(data['diverged'])}; "
        f"projection acted in {data['projection_acted']}.",
        "",
        "| figure | unit | min | median | 95 % | max | worst sample |",
        "|---|---|---|---|---|---|---|",
    ]
    for name, s in data["figures"].items():
        if s is None:
            lines.append(f"| {name} | {UNITS[name]} | | | | | |")
            continue
        lines.append(
            f"| {name} | {s['unit']} | {s['min']:.4g} | {s['median']:.4g} | {s['p95']:.4g} | {s['max']:.4g} "
            f"| {s['worst_index']} |"
        )
    if data.get("worst_check") is not None:
        lines += ["", data["worst_check"]]
    (out_dir / "summary.md").write_text("\n".join(lines) + "\n")


__all__ = ["summarize", "write"]
