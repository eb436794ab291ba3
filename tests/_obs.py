"""A synthetic policy observation for the backend tests (seeded noise RGB, flat depth)."""

import numpy as np

from tampnav_bench.policies.base import PolicyObservation

NAMES = ("front", "left", "back", "right")


def fake_observation(step: int, w: int, h: int, x: float = 0.0) -> PolicyObservation:
    """Four w×h views seeded by ``step``, depth 2 m everywhere, the agent at (x, 0)."""
    rng = np.random.default_rng(step)
    k = np.array([[w / 2, 0, (w - 1) / 2], [0, h / 2, (h - 1) / 2], [0, 0, 1.0]])
    return PolicyObservation(
        step=step, odometry=np.array([x, 0.0, 0.0]), elapsed=float(step), view_names=NAMES,
        intrinsics=k, cam_to_odom=np.tile(np.eye(4), (4, 1, 1)),
        rgb=rng.integers(0, 255, (4, h, w, 3), dtype=np.uint8),
        depth=np.full((4, h, w), 2.0, np.float32))
