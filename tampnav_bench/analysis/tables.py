"""The main comparison table (paper Table 1): R2R-style NE/OS/SR/SPL, RxR-style NE/SR/SPL/nDTW.

Each run is an R2R- or RxR-style run by the benchmark style recorded in its ``config.json``.
Rows are methods: runs that differ only in benchmark/split are one method, shown with its R2R
columns next to its RxR columns, like the paper. NE is the mean over episodes with a finite NE
(the unreachable ones are counted in ``unreach.``); rates are in %.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

from tampnav_bench.analysis.runs import Run, auto_labels, differing_fields, result_fields

#: (column, aggregate key, scale, decimals)
R2R_COLUMNS = (("NE↓", "ne_mean", 1.0, 2), ("OS↑", "oracle_success_mean", 100.0, 1),
               ("SR↑", "success_mean", 100.0, 1), ("SPL↑", "spl_mean", 100.0, 1))
RXR_COLUMNS = (("NE↓", "ne_mean", 1.0, 2), ("SR↑", "success_mean", 100.0, 1),
               ("SPL↑", "spl_mean", 100.0, 1), ("nDTW↑", "ndtw_mean", 100.0, 1))
DETAIL_COLUMNS = (
    ("NE", "ne_mean", 1.0, 2), ("OS", "oracle_success_mean", 100.0, 1),
    ("SR", "success_mean", 100.0, 1), ("SPL", "spl_mean", 100.0, 1),
    ("nDTW", "ndtw_mean", 100.0, 1), ("SDTW", "sdtw_mean", 100.0, 1),
    ("PL", "pl_mean", 1.0, 2), ("dec/ep", "steps_mean", 1.0, 1),
    ("atomic/ep", "atomic_steps_mean", 1.0, 1), ("coll/ep", "collisions_mean", 1.0, 2),
    ("CoT %", "cot_ratio_pooled", 100.0, 1), ("n", "n_episodes", 1.0, 0),
    ("failed", "n_failed", 1.0, 0), ("unreach.", "n_unreachable", 1.0, 0),
)
COLUMNS = {"r2r": R2R_COLUMNS, "rxr": RXR_COLUMNS}


def _cell(agg: dict[str, Any], key: str, scale: float, decimals: int) -> str:
    v = agg.get(key)
    if v is None:
        return "–"
    v = float(v)
    if not math.isfinite(v):
        return "–" if math.isnan(v) else str(v)
    return f"{v * scale:.{decimals}f}"


def method_labels(runs: Sequence[Run]) -> list[str]:
    """Run labels with benchmark and split left out (they become the table's column groups).

    Labels the user gave (``--label``) are kept as they are.
    """
    if runs and all(r.named for r in runs):
        return [r.label for r in runs]
    exclude = ("benchmark", "split")
    if len(runs) == 1 or not differing_fields(runs, exclude):
        return [str(result_fields(r).get("policy", r.label)) for r in runs]
    return auto_labels(runs, exclude=exclude)


def main_rows(runs: Sequence[Run]) -> list[dict[str, Any]]:
    """One flat row per run: label, style, benchmark, split and every aggregate metric."""
    rows = []
    for r, method in zip(runs, method_labels(runs)):
        agg = r.aggregate()
        rows.append({"run": r.label, "method": method, "style": r.style,
                     "benchmark": r.benchmark, "split": r.split, "path": str(r.path), **agg})
    return rows


def main_table_markdown(runs: Sequence[Run]) -> str:
    """The paper-style table: one row per method, R2R and RxR column groups."""
    rows = main_rows(runs)
    groups: dict[str, dict[str, dict[str, Any]]] = {}
    splits: dict[str, set[str]] = {"r2r": set(), "rxr": set()}
    for row in rows:
        groups.setdefault(row["method"], {})
        style = row["style"]
        if style in groups[row["method"]]:  # two runs of one method and style: keep both
            groups.setdefault(row["run"], {})[style] = row
        else:
            groups[row["method"]][style] = row
        splits[style].add(f"{row['benchmark']} {row['split']}")
    styles = [s for s in ("r2r", "rxr") if splits[s]]
    head = ["Method"]
    for s in styles:
        head += [f"{s.upper()} {c}" if len(styles) > 1 else c for c, *_ in COLUMNS[s]]
    lines = ["| " + " | ".join(head) + " |", "|---" * len(head) + "|"]
    for method, by_style in groups.items():
        cells = [method]
        for s in styles:
            agg = by_style.get(s)
            cells += [_cell(agg, k, sc, d) if agg else "–" for _, k, sc, d in COLUMNS[s]]
        lines.append("| " + " | ".join(cells) + " |")
    title = " · ".join(f"{s.upper()} columns: {', '.join(sorted(splits[s]))}" for s in styles)
    return title + "\n\n" + "\n".join(lines) + "\n"


def detail_table_markdown(runs: Sequence[Run]) -> str:
    """Every run with every aggregate (failures and unreachable episodes counted)."""
    head = ["run", "style", "benchmark / split", *(c for c, *_ in DETAIL_COLUMNS)]
    lines = ["| " + " | ".join(head) + " |", "|---" * len(head) + "|"]
    for r in main_rows(runs):
        cells = [r["run"], r["style"], f"{r['benchmark']} / {r['split']}"]
        cells += [_cell(r, k, sc, d) for _, k, sc, d in DETAIL_COLUMNS]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"
