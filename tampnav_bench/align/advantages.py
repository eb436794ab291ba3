"""Group-relative advantages of Two-Level GRPO (paper §3.3.3).

``A_global``: each trajectory's R_global z-scored over the G trajectories of one instruction;
``A_local``: the executed candidate's R_local z-scored over the M candidates of its decision;
``A_S = A_global + A_local`` per step (``A_global`` alone for the "trajectory reward only"
ablation). Decision: z-scores use the population standard deviation (ddof = 0, the group is
the whole population) and a group whose spread is below ``eps`` — constant rewards, or a
single member — has advantage 0 for every member (no signal, never NaN).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

EPS = 1e-6


def zscore(values: Sequence[float], eps: float = EPS) -> np.ndarray:
    """(x − mean) / std over the group; all zeros when std < eps. Non-finite input raises."""
    x = np.asarray(values, dtype=np.float64).reshape(-1)
    if not np.all(np.isfinite(x)):
        raise ValueError(f"advantages need finite rewards, got {x.tolist()}")
    if len(x) == 0:
        return x
    sd = float(x.std())
    if sd < eps:
        return np.zeros_like(x)
    return (x - x.mean()) / sd


def global_advantages(trajectory_rewards: Sequence[float]) -> np.ndarray:
    """A_global of each of the G trajectories."""
    return zscore(trajectory_rewards)


def local_advantage(candidate_rewards: Sequence[float], chosen: int) -> float:
    """A_local of the executed candidate among the M of its decision."""
    z = zscore(candidate_rewards)
    if not 0 <= chosen < len(z):
        raise IndexError(f"chosen candidate {chosen} not in 0..{len(z) - 1}")
    return float(z[chosen])


def step_advantages(trajectory_rewards: Sequence[float],
                    candidate_rewards: Sequence[Sequence[Sequence[float]]],
                    chosen: Sequence[Sequence[int]], *, use_local: bool = True
                    ) -> list[list[float]]:
    """A_S for every step of every trajectory.

    ``candidate_rewards[g][t]`` holds the M R_local values of step t of trajectory g and
    ``chosen[g][t]`` the executed index; ``use_local=False`` gives A_global only.
    """
    g = len(trajectory_rewards)
    if len(candidate_rewards) != g or len(chosen) != g:
        raise ValueError(f"{g} trajectories but {len(candidate_rewards)} candidate lists and "
                         f"{len(chosen)} choice lists")
    a_glob = global_advantages(trajectory_rewards)
    out = []
    for i in range(g):
        steps = []
        for rewards, c in zip(candidate_rewards[i], chosen[i], strict=True):
            a = float(a_glob[i])
            if use_local:
                a += local_advantage(rewards, c)
            steps.append(a)
        out.append(steps)
    return out
