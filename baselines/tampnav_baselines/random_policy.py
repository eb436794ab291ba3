"""The random pointing baseline: a random floor pixel of a random view, then STOP.

The chance level of the pointing action space: what a pointing agent scores without looking
at the instruction or choosing where to go.
"""

from __future__ import annotations

from typing import ClassVar

import numpy as np

from tampnav_baselines._geometry import floor_mask
from tampnav_bench.envs.actions import PointAction, StopAction
from tampnav_bench.policies.base import EpisodeInfo, PolicyObservation, PolicyOutput


class RandomPolicy:
    """Uniformly random floor pixels; STOP after a number of decisions drawn at reset.

    At reset, ``N ~ uniform{min_steps..max_steps}`` (default 3..8) is drawn from
    ``numpy.random.default_rng(seed)``; decisions 0..N−1 point, decision N is STOP. Each
    pointing decision draws a view uniformly among those showing floor, then a pixel uniformly
    among that view's floor pixels (lifted point within ``floor_tol`` of z = 0 in the
    odometry frame, from depth, K and ``cam_to_odom``). A view set with no floor at all
    (never seen in practice) gives a uniformly random pixel of a random view. All randomness
    comes from the seeded generator, so the same seed and observations give the same actions.
    """

    version: ClassVar[str] = "random-v1"
    requires: ClassVar[frozenset[str]] = frozenset({"depth"})

    def __init__(self, min_steps: int = 3, max_steps: int = 8, floor_tol: float = 0.05) -> None:
        if not 0 <= min_steps <= max_steps:
            raise ValueError(f"need 0 <= min_steps <= max_steps, got {min_steps}, {max_steps}")
        self.min_steps = int(min_steps)
        self.max_steps = int(max_steps)
        self.floor_tol = float(floor_tol)
        self._rng = np.random.default_rng(0)
        self._n = self.min_steps

    def reset(self, episode: EpisodeInfo, seed: int) -> None:
        """Seed the generator and draw the number of pointing decisions."""
        self._rng = np.random.default_rng(seed)
        self._n = int(self._rng.integers(self.min_steps, self.max_steps + 1))

    def act(self, obs: PolicyObservation) -> PolicyOutput:
        """A random floor pixel, or STOP once the drawn number of decisions is spent."""
        if obs.step >= self._n:
            return PolicyOutput(StopAction(), extra={"n_steps": self._n})
        if obs.depth is None:
            raise ValueError("RandomPolicy needs 'depth' in the observation")
        masks = [floor_mask(obs.depth[v], obs.intrinsics, obs.cam_to_odom[v], self.floor_tol)
                 for v in range(len(obs.view_names))]
        views = [v for v, m in enumerate(masks) if m.any()]
        h, w = obs.depth.shape[1:]
        if views:
            v = views[int(self._rng.integers(len(views)))]
            flat = np.flatnonzero(masks[v])
            row, col = divmod(int(flat[self._rng.integers(len(flat))]), w)
            floor = True
        else:
            v = int(self._rng.integers(len(obs.view_names)))
            row, col = int(self._rng.integers(h)), int(self._rng.integers(w))
            floor = False
        return PolicyOutput(PointAction(view=v, u=float(col), v=float(row)),
                            extra={"floor": floor})
