"""``tampnav-bench check``: run the contract checkers over everything registered.

Usage::

    tampnav-bench check
"""

from __future__ import annotations

import argparse
import traceback


def add_parser(sub: argparse._SubParsersAction) -> None:
    """Register ``check``."""
    p = sub.add_parser("check", help="check every registered env, policy and metric")
    p.set_defaults(func=_check)


def _check(args: argparse.Namespace) -> int:
    from tampnav_bench.checks import all_checks

    failed = 0
    for label, fn in all_checks():
        try:
            fn()
            print(f"ok    {label}")
        except Exception as e:  # noqa: BLE001 - report every failing component
            failed += 1
            print(f"FAIL  {label}: {type(e).__name__}: {e}")
            traceback.print_exc(limit=2)
    return 1 if failed else 0
