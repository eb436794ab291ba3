"""The v1 and v2 main tables side by side, from the two reports' ``tables/main.csv``.

    python reports/proc-v2-val_unseen/v1_beside_v2.py

Reads ``reports/proc-v1-val_unseen/tables/main.csv`` and this folder's ``tables/main.csv``
(both written by ``tampnav-bench report``) and writes ``v1_beside_v2.md``: per method the
R2R columns (NE, OS, SR, SPL) on r2r-proc-v1 and r2r-proc-v2 val_unseen and the change.
Only full-split runs are paired. The v1 report has forward on a 100-episode sample only, so
its full run (``runs/r2r-proc-v1/val_unseen/forward``, made by ``reports/world2/reproduce.sh``)
is read from its run folder when present; a method without a full run shows "—".
"""

from __future__ import annotations

import csv
from pathlib import Path

HERE = Path(__file__).resolve().parent
V1 = HERE.parent / "proc-v1-val_unseen" / "tables" / "main.csv"
V2 = HERE / "tables" / "main.csv"
#: Row label in each table per method (v1's TAMP-Nav run is its default, reasoning=auto).
METHODS = (
    ("oracle", "oracle full", "oracle"),
    ("random", "random full", "random"),
    ("forward", "forward full", "forward"),
    ("blind", "blind full", "blind"),
    ("TAMP-Nav (reference)", "tampnav reasoning=auto full", "tampnav"),
)
COLUMNS = (("NE↓", "ne_mean", 1.0), ("OS↑", "oracle_success_mean", 100.0),
           ("SR↑", "success_mean", 100.0), ("SPL↑", "spl_mean", 100.0))


ROOT = HERE.parent.parent
#: v1 full runs missing from the v1 report, by the row label they stand for.
V1_RUNS = {"forward full": ROOT / "runs/r2r-proc-v1/val_unseen/forward"}
#: Run folder names of the v1 rows (reports/reproduce.sh).
V1_FOLDERS = {"oracle full": "oracle", "random full": "random", "forward full": "forward",
              "blind full": "blind", "tampnav reasoning=auto full": "tampnav-auto"}


def _sr_ci(folder: Path) -> str:
    """"[a, b]" (SR in %, 95 % bootstrap) of a run folder, or "—" when it is absent."""
    if not (folder / "config.json").is_file():
        return "—"
    from tampnav_bench.analysis.runs import load_run
    from tampnav_bench.analysis.stats import bootstrap_mean_ci

    _, lo, hi = bootstrap_mean_ci(load_run(folder).metric("success"))
    return f"[{100 * lo:.1f}, {100 * hi:.1f}]"


def _rows(path: Path) -> dict[str, dict[str, str]]:
    with open(path, newline="") as f:
        return {r["method"]: r for r in csv.DictReader(f) if r["style"] == "r2r"}


def _run_row(folder: Path) -> dict[str, str] | None:
    """A main.csv-like row from a run folder (None when the folder is absent)."""
    if not (folder / "config.json").is_file():
        return None
    from tampnav_bench.analysis.runs import load_run

    run = load_run(folder)
    return {k: str(v) for k, v in run.aggregate().items()} | {
        "n_episodes": str(len(run.records))}


def _cell(row: dict[str, str] | None, key: str, scale: float) -> str:
    return "—" if row is None or not row.get(key) else f"{float(row[key]) * scale:.1f}"


def main() -> None:
    v1, v2 = _rows(V1), _rows(V2)
    for label, folder in V1_RUNS.items():
        v1.setdefault(label, _run_row(folder))  # type: ignore[arg-type]
    head = " | ".join(f"{c} v1 | {c} v2" for c, _, _ in COLUMNS)
    lines = [
        "# r2r-proc-v1 vs r2r-proc-v2, val_unseen (1,839 episodes each)",
        "",
        f"Made by `python {Path(__file__).relative_to(HERE.parent.parent)}` from "
        f"`{V1.relative_to(HERE.parent.parent)}` and `{V2.relative_to(HERE.parent.parent)}`. "
        "NE in metres, OS / SR / SPL in %. SR CI: 95 % percentile bootstrap over episodes "
        "(10,000 resamples, seed 0), from the run folders under `runs/` when present.",
        "",
        f"| method | {head} | SR CI v1 | SR CI v2 | n v1 | n v2 |",
        "|---|" + "---|" * (2 * len(COLUMNS) + 4),
    ]
    for name, k1, k2 in METHODS:
        a, b = v1.get(k1), v2.get(k2)
        cells = " | ".join(f"{_cell(a, key, s)} | {_cell(b, key, s)}" for _, key, s in COLUMNS)
        cis = " | ".join(_sr_ci(ROOT / "runs" / bench / "val_unseen" / folder)
                         for bench, folder in (("r2r-proc-v1", V1_FOLDERS.get(k1, "")),
                                               ("r2r-proc-v2", k2)))
        lines.append(f"| {name} | {cells} | {cis} | {a['n_episodes'] if a else '—'} | "
                     f"{b['n_episodes'] if b else '—'} |")
    (HERE / "v1_beside_v2.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
