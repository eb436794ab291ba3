"""``tampnav-bench``: the command line.

Usage::

    tampnav-bench scenes build --seed 7 --size medium --out /tmp/scenes
    tampnav-bench scenes preview house-gen-v1-medium-s0007 --out /tmp/preview
    tampnav-bench scenes list
    tampnav-bench check

Each subcommand lives in its own module under ``tampnav_bench/cli/`` and registers itself
here with one line.
"""

from __future__ import annotations

import argparse
import os
import sys

from tampnav_bench.errors import TampNavError


def _setup_gl() -> None:
    # Headless rendering: EGL works with Mesa on CPU and with NVIDIA drivers alike.
    os.environ.setdefault("MUJOCO_GL", "egl")
    os.environ.setdefault("PYOPENGL_PLATFORM", os.environ["MUJOCO_GL"])


def build_parser() -> argparse.ArgumentParser:
    """The full argument parser (one subparser per command module)."""
    from tampnav_bench.cli import check, scenes

    parser = argparse.ArgumentParser(
        prog="tampnav-bench", description="MuJoCo benchmark for pointing VLN agents."
    )
    sub = parser.add_subparsers(dest="command", required=True)
    for module in (scenes, check):
        module.add_parser(sub)
    for name in ("run", "episodes", "depth_noise", "report", "replay", "analyze", "align", "data",
                 "merge"):
        mod = _optional_module(name)
        if mod is not None:
            mod.add_parser(sub)
    return parser


def _optional_module(name: str):
    import importlib

    try:
        return importlib.import_module(f"tampnav_bench.cli.{name}")
    except ModuleNotFoundError as e:
        if e.name == f"tampnav_bench.cli.{name}":
            return None
        raise


def main(argv: list[str] | None = None) -> int:
    """Entry point: parse, dispatch, and turn expected errors into a message and exit 2."""
    _setup_gl()
    args = build_parser().parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except TampNavError as e:
        print(f"tampnav-bench: error: {e}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
