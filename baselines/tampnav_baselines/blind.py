"""The blind baseline: instruction keywords to metric waypoints, no images at all.

A language-only lower bound (VLN's "unimodal" baseline): how far the instruction's turn
words alone get an agent, with no perception. It asks for nothing, so it costs no rendering.
"""

from __future__ import annotations

import math
import re
from typing import ClassVar

from tampnav_bench.envs.actions import StopAction, WaypointAction
from tampnav_bench.policies.base import EpisodeInfo, PolicyObservation, PolicyOutput

_SENTENCE = re.compile(r"[.!?;\n]+")
_WORD = re.compile(r"[^\W\d_]+", re.UNICODE)
_TURNS: dict[str, float] = {
    "around": math.pi,
    "back": math.pi,
    "left": math.pi / 2,
    "right": -math.pi / 2,
}


_STOPS = frozenset({"stop", "wait"})


def instruction_headings(instruction: str) -> list[float]:
    """One relative heading per non-empty sentence, from its first turn keyword.

    ``around``/``back`` → π, ``left`` → +π/2, ``right`` → −π/2 (whole words,
    case-insensitive), none → 0 (straight on). A sentence starting with "stop" or "wait"
    ("Stop by the bed.") ends the plan.
    """
    out = []
    for sentence in _SENTENCE.split(instruction):
        words = [w.lower() for w in _WORD.findall(sentence)]
        if not words:
            continue
        if words[0] in _STOPS:
            break
        out.append(next((_TURNS[w] for w in words if w in _TURNS), 0.0))
    return out


class BlindPolicy:
    """Instruction only: one :class:`WaypointAction` per sentence, then STOP.

    Each sentence becomes a waypoint ``distance`` metres (default 2.5) away at the heading
    of its first turn keyword relative to the current heading (see
    :func:`instruction_headings`); at most ``max_waypoints`` of them, then STOP. Requires no
    observation (``requires`` is empty) and is deterministic.
    """

    version: ClassVar[str] = "blind-v1"
    requires: ClassVar[frozenset[str]] = frozenset()

    def __init__(self, distance: float = 2.5, max_waypoints: int = 10) -> None:
        if not 0 <= distance <= 5.0:
            raise ValueError(f"distance must be in [0, 5] m, got {distance}")
        self.distance = float(distance)
        self.max_waypoints = int(max_waypoints)
        self._plan: list[float] = []

    def reset(self, episode: EpisodeInfo, seed: int) -> None:
        """Parse the instruction into the episode's waypoint headings."""
        self._plan = instruction_headings(episode.instruction)[: self.max_waypoints]

    def act(self, obs: PolicyObservation) -> PolicyOutput:
        """The next sentence's waypoint, or STOP when the plan is spent."""
        if obs.step >= len(self._plan):
            return PolicyOutput(StopAction())
        heading = self._plan[obs.step]
        return PolicyOutput(WaypointAction(distance=self.distance, heading=heading),
                            extra={"sentence": obs.step})
