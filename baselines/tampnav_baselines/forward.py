"""The go-forward baseline: point at the centre of the front view, then STOP.

A structural lower bound: it uses neither the instruction nor the images' content.
"""

from __future__ import annotations

from typing import ClassVar

from tampnav_bench.envs.actions import PointAction, StopAction
from tampnav_bench.policies.base import EpisodeInfo, PolicyObservation, PolicyOutput


class ForwardPolicy:
    """Always the centre pixel ((W−1)/2, (H−1)/2, rounded) of the front view (view 0).

    STOP after ``n_steps`` pointing decisions (default 5): success needs an explicit STOP
    near the goal, so a policy that never stops could never succeed and would only measure
    the decision budget. The centre pixel usually lifts onto the wall or furniture ahead;
    the controller snaps it onto the navigable map, so each step walks straight ahead.
    """

    version: ClassVar[str] = "forward-v1"
    requires: ClassVar[frozenset[str]] = frozenset({"depth"})

    def __init__(self, n_steps: int = 5, view: int | str = 0) -> None:
        if n_steps < 0:
            raise ValueError(f"n_steps must be >= 0, got {n_steps}")
        self.n_steps = int(n_steps)
        self.view = view

    def reset(self, episode: EpisodeInfo, seed: int) -> None:
        """Start an episode (deterministic; nothing to reset)."""

    def act(self, obs: PolicyObservation) -> PolicyOutput:
        """The front view's centre pixel, or STOP after ``n_steps`` decisions."""
        if obs.step >= self.n_steps:
            return PolicyOutput(StopAction())
        if obs.depth is not None:
            h, w = obs.depth.shape[1:]
        else:  # the principal point of an OpenCV K is ((W−1)/2, (H−1)/2)
            w, h = round(2 * obs.intrinsics[0, 2] + 1), round(2 * obs.intrinsics[1, 2] + 1)
        u, v = int(round((w - 1) / 2)), int(round((h - 1) / 2))
        return PolicyOutput(PointAction(view=self.view, u=float(u), v=float(v)))
