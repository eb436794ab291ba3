"""Statistics of episode sets: counts, path and instruction lengths, long-horizon bins.

Pure functions over :class:`~tampnav_bench.episodes.schema.Episode` lists (no I/O), used by
``tampnav-bench episodes stats`` and the tests. The long-horizon subset follows TAMP-Nav:
reference paths over 12.5 m (50 forward actions of 0.25 m), binned by 10 actions (2.5 m)
from 50 to 210 and beyond.
"""

from __future__ import annotations

import math
import re
from collections.abc import Iterable, Sequence
from typing import Any

import numpy as np

from tampnav_bench.episodes.schema import Episode
from tampnav_bench.metrics import path_length

#: Forward step of VLN-CE, metres.
STEP = 0.25
#: Lower edges (metres) of the long-horizon bins; the last bin is open (210+ actions).
LONG_BIN_EDGES = tuple(STEP * a for a in range(50, 211, 10))
#: Bin labels in forward actions: ``50-59`` ... ``200-209``, ``210+``.
LONG_BIN_LABELS = tuple(
    f"{a}-{a + 9}" if a < 210 else f"{a}+" for a in range(50, 211, 10)
)

_SENTENCE_END = re.compile(r"[.!?](?:\s|$)")


def long_bin(length: float) -> int | None:
    """Index of the long-horizon bin of a reference length (metres), None at or below 12.5 m."""
    if not length > LONG_BIN_EDGES[0]:
        return None
    steps = length / STEP
    return min(int((steps - 50) // 10), len(LONG_BIN_EDGES) - 1)


def long_horizon_bins(lengths: Iterable[float]) -> dict[str, int]:
    """Count of reference lengths per long-horizon bin (every bin listed, zeros included)."""
    counts = [0] * len(LONG_BIN_EDGES)
    for x in lengths:
        b = long_bin(x)
        if b is not None:
            counts[b] += 1
    return dict(zip(LONG_BIN_LABELS, counts))


def distribution(values: Sequence[float]) -> dict[str, float]:
    """Mean, median, 10th and 90th percentile, min and max of ``values`` (NaN when empty)."""
    a = np.asarray(values, dtype=float)
    if not len(a):
        return {k: math.nan for k in ("mean", "median", "p10", "p90", "min", "max")}
    return {
        "mean": float(a.mean()),
        "median": float(np.median(a)),
        "p10": float(np.percentile(a, 10)),
        "p90": float(np.percentile(a, 90)),
        "min": float(a.min()),
        "max": float(a.max()),
    }


def word_count(text: str) -> int:
    """Words of an instruction (whitespace-separated)."""
    return len(text.split())


def sentence_count(text: str) -> int:
    """Sentences of an instruction (ending in ``.``, ``!`` or ``?``; at least one)."""
    return max(1, len(_SENTENCE_END.findall(text.strip())))


def reference_length(ep: Episode) -> float:
    """Length of the episode's reference path, metres."""
    return path_length(np.asarray(ep.reference_path, dtype=float))


def geodesic_distance(ep: Episode) -> float:
    """``info.geodesic_distance`` (NaN when absent)."""
    v = ep.info.get("geodesic_distance")
    return float(v) if isinstance(v, int | float) else math.nan


def split_stats(episodes: Sequence[Episode]) -> dict[str, Any]:
    """Everything ``episodes stats`` prints for one set of episodes."""
    ref = [reference_length(e) for e in episodes if e.reference_path]  # none in test splits
    geo = [geodesic_distance(e) for e in episodes]
    texts = [e.instruction.instruction_text for e in episodes]
    long = long_horizon_bins(ref)
    tokens = [e.instruction.instruction_tokens for e in episodes
              if e.instruction.instruction_tokens is not None]
    return {
        "tokens": _token_stats(tokens),
        "episodes": len(episodes),
        "houses": len({e.scene_id for e in episodes}),
        "with_goal": sum(e.has_goal for e in episodes),
        "geodesic_m": distribution([g for g in geo if math.isfinite(g)]),
        "reference_m": distribution(ref),
        "words": distribution([word_count(t) for t in texts]),
        "sentences": distribution([sentence_count(t) for t in texts]),
        "long_horizon": {"episodes": sum(long.values()), "bins": long},
    }


def _token_stats(tokens: Sequence[Sequence[int]]) -> dict[str, Any] | None:
    """Token counts without padding (index 0, R2R's PAD) and the padded length, if any.

    R2R-CE ships two releases: "preprocessed" pads every instruction to 200 tokens, "minimal"
    does not; ``padded_to`` tells them apart (None when lengths differ).
    """
    if not tokens:
        return None
    lengths = {len(t) for t in tokens}
    unpadded = [len(t) - next((i for i, x in enumerate(reversed(t)) if x != 0), len(t))
                for t in tokens]
    return {"unpadded": distribution(unpadded),
            "padded_to": lengths.pop() if len(lengths) == 1 else None}


def format_stats(name: str, s: dict[str, Any]) -> str:
    """A human-readable block for one split's statistics."""

    def row(label: str, d: dict[str, float], unit: str = "") -> str:
        return (f"  {label:<12} mean {d['mean']:6.2f}{unit}  median {d['median']:6.2f}  "
                f"p10 {d['p10']:6.2f}  p90 {d['p90']:6.2f}  max {d['max']:6.2f}")

    lh = s["long_horizon"]
    bins = "  ".join(f"{k}:{v}" for k, v in lh["bins"].items())
    lines = [
        f"{name}: {s['episodes']} episodes, {s['houses']} scenes"
        + ("" if s.get("with_goal", s["episodes"]) == s["episodes"] else
           f" ({s['with_goal']} with a goal; the others are test-split episodes)"),
        row("geodesic m", s["geodesic_m"]),
        row("reference m", s["reference_m"]),
        row("words", s["words"]),
        row("sentences", s["sentences"]),
        *([row("tokens", s["tokens"]["unpadded"]) + "  (" + (
            f"padded to {s['tokens']['padded_to']})" if s["tokens"]["padded_to"] else
            "unpadded)")] if s.get("tokens") else []),
        f"  long horizon (reference > 12.5 m): {lh['episodes']} episodes; bins (forward "
        f"actions): {bins}",
    ]
    return "\n".join(lines)
