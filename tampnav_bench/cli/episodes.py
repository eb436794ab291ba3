"""``tampnav-bench episodes``: statistics of the benchmarks and their regeneration.

Usage::

    tampnav-bench episodes stats [--benchmark r2r-proc-v1] [--split val_unseen] [--json]
    tampnav-bench episodes build --benchmark r2r-proc-v1 [--out DIR] [--split S] [--processes 2]
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path


def add_parser(sub: argparse._SubParsersAction) -> None:
    """Register ``episodes`` and its subcommands."""
    p = sub.add_parser("episodes", help="benchmark episode sets: statistics and regeneration")
    esub = p.add_subparsers(dest="episodes_command", required=True)

    s = esub.add_parser("stats", help="counts, path and instruction lengths, long-horizon bins")
    s.add_argument("--benchmark", action="append", default=None,
                   help="benchmark id or folder (repeatable; default: all)")
    s.add_argument("--split", action="append", default=None,
                   help="split name (repeatable; default: all)")
    s.add_argument("--json", action="store_true", help="print JSON instead of text")
    s.set_defaults(func=_stats)

    b = esub.add_parser("build", help="regenerate a benchmark's split files and manifest")
    b.add_argument("--benchmark", action="append", default=None,
                   help="benchmark id (repeatable; default: all known benchmarks)")
    b.add_argument("--out", type=Path, default=None,
                   help="parent folder; files go to OUT/<benchmark>/ (default: episodes/)")
    b.add_argument("--split", action="append", default=None,
                   help="only these splits (repeatable; default: all)")
    b.add_argument("--processes", type=int, default=2, help="worker processes (default 2)")
    b.set_defaults(func=_build)


def _stats(args: argparse.Namespace) -> int:
    from tampnav_bench.episodes.benchmarks import benchmark_registry, get_benchmark
    from tampnav_bench.episodes.stats import format_stats, split_stats

    names = args.benchmark or list(benchmark_registry().names())
    out: dict[str, dict[str, object]] = {}
    for name in names:
        bench = get_benchmark(name)
        splits = args.split or list(bench.splits)
        out[bench.benchmark_id] = {
            split: split_stats(bench.episodes(split)) for split in splits
        }
    if args.json:
        json.dump(out, sys.stdout, indent=1)
        print()
        return 0
    for bid, splits in out.items():
        for split, st in splits.items():
            print(format_stats(f"{bid} {split}", st))  # type: ignore[arg-type]
    return 0


def _build(args: argparse.Namespace) -> int:
    from tampnav_bench.episodes.generate import BENCHMARKS, build_benchmark

    for name in args.benchmark or list(BENCHMARKS):
        t0 = time.perf_counter()
        path = build_benchmark(name, args.out, processes=args.processes, splits=args.split,
                               log=lambda m: print(m, flush=True))
        print(f"{name}: written to {path} in {time.perf_counter() - t0:.0f} s", flush=True)
    return 0
