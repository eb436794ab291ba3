"""Where things live: the committed repository data and the per-user scene cache."""

from __future__ import annotations

import os
from pathlib import Path

#: The repository root (holds ``scenes/``, ``episodes/``, ``baselines/``) for a source checkout.
REPO_ROOT = Path(__file__).resolve().parent.parent


def committed_scenes_dir() -> Path:
    """The tiny scenes committed for CI (``scenes/`` at the repository root)."""
    return Path(os.environ.get("TAMPNAV_SCENES_DIR", REPO_ROOT / "scenes"))


def cache_dir() -> Path:
    """Per-user cache for generated scenes and collision decompositions.

    ``$TAMPNAV_CACHE`` wins, then ``$XDG_CACHE_HOME/tampnav-bench``, then
    ``~/.cache/tampnav-bench``.
    """
    if env := os.environ.get("TAMPNAV_CACHE"):
        return Path(env)
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "tampnav-bench"
