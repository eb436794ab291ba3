"""The policy contract: what a navigation policy receives and what it returns.

A policy is reset with the *public* part of an episode (its instruction) and then called
once per decision with a :class:`PolicyObservation`: the views it asked for, and its
odometry pose relative to the episode start (the frame the paper's Space-Time Indicators
encode). It answers with a :class:`PolicyOutput`: an action (pixel, atomic, waypoint or
stop), optionally with reasoning text and a flag saying that it reasoned.

Policies declare what they need in ``requires``; the harness renders only that (a blind
policy costs no rendering). Privileged baselines (the oracles) add ``"privileged"`` and then
receive :class:`PrivilegedInfo` in ``obs.privileged``: an explicit, visible channel, never a
handle on the environment.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, ClassVar, Protocol, runtime_checkable

import numpy as np

from tampnav_bench.envs.actions import Action

#: What a policy may ask for.
REQUIREMENTS = frozenset({"rgb", "depth", "semantic", "privileged"})


@dataclass(frozen=True)
class EpisodeInfo:
    """The public part of an episode, given to ``Policy.reset``."""

    episode_id: str
    scene_id: str
    instruction: str
    language: str = "en-US"


@dataclass(frozen=True)
class PrivilegedInfo:
    """Ground truth for oracle baselines only, in the odometry frame (start pose = origin)."""

    goal: np.ndarray
    """(3,) goal position."""
    path: np.ndarray
    """(N, 3) geodesic shortest path from the current position to the goal."""
    geodesic_to_goal: float


@dataclass(frozen=True)
class PolicyObservation:
    """One decision's input.

    Poses are in the odometry frame: x ahead and y left of the start pose, z up from the
    floor, yaw counter-clockwise from the start heading.
    """

    step: int
    """Index of this decision in the episode (0-based)."""
    odometry: np.ndarray
    """(3,) (x, y, yaw) of the agent."""
    elapsed: float
    """Simulated seconds since the episode start."""
    view_names: tuple[str, ...]
    intrinsics: np.ndarray
    """(3, 3) OpenCV K shared by all views."""
    cam_to_odom: np.ndarray
    """(V, 4, 4) OpenCV camera poses in the odometry frame."""
    rgb: np.ndarray | None = None
    """(V, H, W, 3) uint8, when required."""
    depth: np.ndarray | None = None
    """(V, H, W) float32 metres, when required."""
    semantic: np.ndarray | None = None
    """(V, H, W) int32 class ids (``tampnav_bench.scenes.categories``), when required."""
    privileged: PrivilegedInfo | None = None
    last_outcome: dict[str, Any] | None = None
    """What the previous action did (status, collisions), or None at the first step."""


@dataclass(frozen=True)
class PolicyOutput:
    """One decision's answer."""

    action: Action
    reasoning: str | None = None
    reasoned: bool = False
    extra: dict[str, Any] = field(default_factory=dict)
    """Anything JSON-serialisable to keep in the episode record (e.g. raw model output)."""


@runtime_checkable
class Policy(Protocol):
    """A navigation policy. Implementations are plain classes; no base class is needed."""

    requires: ClassVar[frozenset[str]]

    def reset(self, episode: EpisodeInfo, seed: int) -> None:
        """Start an episode; all the policy's randomness must come from ``seed``."""

    def act(self, obs: PolicyObservation) -> PolicyOutput:
        """Choose the next action."""

    # Optional: ``close(self) -> None`` releases what the policy holds (connections, model
    # memory). The harness calls it once when a worker ends (not part of the Protocol, so
    # policies without it still satisfy ``isinstance(p, Policy)``).


@runtime_checkable
class SnapshotPolicy(Policy, Protocol):
    """Optional extension: a policy whose episode state can be saved and restored.

    The whole state (memory, RNG, backend), so branching rollouts (``tampnav_bench.align``)
    can try several candidate actions from one decision. ``set_state(get_state())`` must
    make the next ``act`` answer exactly as it would have without the detour.
    """

    def get_state(self) -> Any:
        """An opaque snapshot (never mutated afterwards)."""

    def set_state(self, state: Any) -> None:
        """Restore a snapshot from :meth:`get_state`."""
