"""The atomic-action oracle: VLN-CE's shortest-path follower (STOP/FORWARD/LEFT/RIGHT).

The reference point for the atomic action space, as the pointing oracle is for pixels: it
shows what the 0.25 m / 15° discretisation and the 500-step budget cost on the same episodes.
"""

from __future__ import annotations

import math
from typing import ClassVar

import numpy as np

from tampnav_baselines._geometry import point_along, relative_heading, straight_reach
from tampnav_bench.envs.actions import AtomicAction
from tampnav_bench.policies.base import EpisodeInfo, PolicyObservation, PolicyOutput

STOP, FORWARD, LEFT, RIGHT = 0, 1, 2, 3


class OracleAtomicPolicy:
    """Privileged shortest-path follower with VLN-CE atomic actions.

    STOP when the geodesic distance to the goal is below ``stop_distance``; otherwise take
    the privileged path point ``lookahead`` metres ahead (arc length) and TURN LEFT/RIGHT
    (15°) while the heading error to it exceeds ``max_heading_error`` (7.5°, half a turn, so
    it never oscillates), else FORWARD (0.25 m). Run it with ``max_decisions`` ≥ the atomic
    budget (500): every atomic action is one decision.
    """

    version: ClassVar[str] = "oracle-atomic-v1"
    requires: ClassVar[frozenset[str]] = frozenset({"privileged"})

    def __init__(
        self,
        lookahead: float = 0.5,
        stop_distance: float = 1.0,
        max_heading_error_deg: float = 7.5,
        corner_tol: float = 0.03,
        min_lookahead: float = 0.1,
    ) -> None:
        self.lookahead = float(lookahead)
        self.stop_distance = float(stop_distance)
        self.max_heading_error = math.radians(max_heading_error_deg)
        self.corner_tol = float(corner_tol)
        self.min_lookahead = float(min_lookahead)

    def reset(self, episode: EpisodeInfo, seed: int) -> None:
        """Start an episode (deterministic; nothing to reset)."""

    def act(self, obs: PolicyObservation) -> PolicyOutput:
        """One atomic action towards the path point ``lookahead`` ahead."""
        priv = obs.privileged
        if priv is None:
            raise ValueError("OracleAtomicPolicy needs 'privileged' in the observation")
        geo = float(priv.geodesic_to_goal)
        if geo < self.stop_distance:
            return PolicyOutput(AtomicAction(STOP), extra={"geodesic": round(geo, 3)})
        path = np.asarray(priv.path, dtype=np.float64)[:, :2]
        if len(path) == 0:  # unreachable: head for the goal in a straight line
            target = np.asarray(priv.goal, dtype=np.float64)[:2]
        else:
            reach = straight_reach(path, self.lookahead, self.corner_tol)
            target = point_along(path, max(reach, self.min_lookahead))
        _, err = relative_heading(obs.odometry, target)
        if err > self.max_heading_error:
            action = LEFT
        elif err < -self.max_heading_error:
            action = RIGHT
        else:
            action = FORWARD
        return PolicyOutput(AtomicAction(action), extra={"heading_error": round(err, 4)})
