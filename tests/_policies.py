"""Fault-injection policies for the harness tests (importable by spawned worker processes)."""

from __future__ import annotations

import time

import numpy as np

from tampnav_bench.envs.actions import PointAction, StopAction
from tampnav_bench.policies.base import PolicyOutput


class FloorWalker:
    """Points at a random floor-level pixel of a random view, stops after ``n`` decisions."""

    requires = frozenset({"depth"})
    version = "floor-walker-test"

    def __init__(self, n: int = 3, sleep: float = 0.0) -> None:
        self.n = n
        self.sleep = sleep

    def reset(self, episode, seed):
        self.rng = np.random.default_rng(seed)
        self.instruction = episode.instruction

    def act(self, obs):
        if self.sleep:
            time.sleep(self.sleep)
        if obs.step >= self.n:
            return PolicyOutput(StopAction())
        view = int(self.rng.integers(0, 4))
        u = int(self.rng.integers(60, 220))
        return PolicyOutput(PointAction(view=view, u=u, v=250), reasoned=obs.step == 0,
                            reasoning="start" if obs.step == 0 else None)


class Crashes(FloorWalker):
    """Raises on its second decision."""

    def act(self, obs):
        if obs.step == 1:
            raise RuntimeError("boom")
        return super().act(obs)


class Hangs(FloorWalker):
    """Sleeps far past the step timeout on its first decision."""

    def act(self, obs):
        if obs.step == 0:
            time.sleep(30)
        return super().act(obs)


class Garbage(FloorWalker):
    """Returns junk: a string, then an out-of-image pixel, then stops."""

    def act(self, obs):
        if obs.step == 0:
            return "turn left please"
        if obs.step == 1:
            return PolicyOutput(PointAction(view=0, u=9999, v=10))
        return PolicyOutput(StopAction())


class SnapshotWalker:
    """Points at a random floor pixel on a per-(seed, step, stream) generator; a SnapshotPolicy
    for the branching-rollout tests (stops at decision ``n``)."""

    requires = frozenset({"depth"})
    version = "snapshot-walker-test"

    def __init__(self, n: int = 3) -> None:
        self.n = n
        self.seed, self.stream = 0, 0

    def reset(self, episode, seed):
        self.seed, self.stream = seed, 0

    def get_state(self):
        return (self.seed, self.stream)

    def set_state(self, state):
        self.seed, self.stream = state

    def set_sample_stream(self, j):
        self.stream = j

    def act(self, obs):
        if obs.step >= self.n:
            return PolicyOutput(StopAction())
        rng = np.random.default_rng([self.seed, obs.step, self.stream])
        w = obs.depth.shape[2]
        think = bool(rng.integers(0, 2))
        return PolicyOutput(PointAction(view=int(rng.integers(0, 4)),
                                        u=int(rng.integers(w // 5, 4 * w // 5)), v=250),
                            reasoned=think, reasoning="why" if think else None)
