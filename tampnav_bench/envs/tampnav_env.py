"""``TampNav-v0``: the Gymnasium environment of a pointing VLN agent in a MuJoCo house.

Description
    The agent sees ``V`` egocentric RGB-D views (four by default: front, left, back, right),
    and acts by pointing at a pixel, by a VLN-CE atomic action or by a metric waypoint (see
    ``tampnav_bench.envs.actions``). One step is one high-level decision; the low-level
    controller executes it with MuJoCo physics.

Observation space (Dict)
    ``rgb`` (V, H, W, 3) uint8; ``depth`` (V, H, W) float32 metres (planar z-depth; 0 where
    no surface lies within range, as depth cameras report invalid readings);
    ``semantic`` (V, H, W) int32 class ids (only with ``semantic=True``); ``pose`` (3,)
    float64 world (x, y, yaw); ``odometry`` (3,) float64 (dx, dy, dyaw) relative to the
    episode start in the start frame (x ahead, y left), what a robot's odometry reports.

Info
    ``intrinsics`` (3, 3) K and ``cam_to_world`` (V, 4, 4) OpenCV poses of the returned
    observation; ``geodesic_to_goal``; ``outcome`` (the executed low-level action: status,
    trajectory at ≤ 0.25 m, collisions, sim time); ``invalid_action`` (None or the reason);
    ``success`` (after STOP); ``episode_id``.

Rewards
    Progress: the decrease of the geodesic distance to the goal, in metres, per step; a STOP
    within 3.0 m of the goal adds +5. Invalid actions give 0 and leave the agent in place.

Start and end
    ``reset(options={"task": NavTask, "scene": name})`` sets a task; without one, a start and
    a goal ≥ 2 m apart (geodesically) are sampled from ``np_random``. The episode terminates
    on STOP and is truncated after ``max_decisions`` steps.

Invalid actions
    A pixel outside the image, NaN, an unknown view or kind never crashes the simulator: the
    step returns the same observation, reward 0, ``info["invalid_action"]`` = the reason,
    and counts as a decision.

Version history
    v0: initial release.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from tampnav_bench.envs.actions import (
    AtomicAction,
    PointAction,
    StopAction,
    WaypointAction,
    action_space,
    parse_action,
)
from tampnav_bench.errors import InvalidActionError
from tampnav_bench.metrics import SUCCESS_DISTANCE
from tampnav_bench.scenes.mjcf import ZFAR_M
from tampnav_bench.scenes.scene import Scene, get_scene
from tampnav_bench.sim.agent import AgentSpec
from tampnav_bench.sim.controller import ActionOutcome, ControllerConfig
from tampnav_bench.sim.rig import CameraRig, get_rig
from tampnav_bench.sim.simulator import Observation, Simulator

DEFAULT_SCENE = "house-gen-v1-tiny-s0000"
#: Bound of the pose/odometry boxes in metres (any house fits; keeps the spaces finite).
POSE_LIMIT = 1.0e4
SUCCESS_BONUS = 5.0


@dataclass(frozen=True)
class NavTask:
    """What one episode asks, in the MuJoCo world frame (z up)."""

    start: tuple[float, float]
    start_yaw: float
    goal: tuple[float, float, float]
    instruction: str = ""
    episode_id: str = ""
    reference_path: tuple[tuple[float, float, float], ...] = field(default=())


class TampNavEnv(gym.Env):
    """Pointing VLN in a MuJoCo house; see the module docstring for the full contract."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": 2}

    def __init__(
        self,
        scene: Scene | str = DEFAULT_SCENE,
        task: NavTask | None = None,
        *,
        rig: CameraRig | str = "paper",
        agent: AgentSpec | None = None,
        semantic: bool = False,
        shadows: bool = False,
        max_decisions: int = 50,
        controller: ControllerConfig | None = None,
        render_mode: str | None = None,
        render_images: bool = True,
    ) -> None:
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode {render_mode!r} not in {self.metadata['render_modes']}")
        self.render_mode = render_mode
        self._agent = agent or AgentSpec()
        self._rig = get_rig(rig) if isinstance(rig, str) else rig
        self._semantic = semantic
        self._shadows = shadows
        self._controller_cfg = controller
        self.max_decisions = max_decisions
        self.render_images = render_images
        #: Optional perturbation of the selected pixel's depth (the depth-noise protocol).
        self.depth_noise: Callable[[float], float] | None = None
        self._fixed_task = task
        self._task = task
        self.sim = self._make_sim(scene)
        v, h, w = self._rig.n_views, self._rig.height, self._rig.width
        obs = {
            "rgb": spaces.Box(0, 255, (v, h, w, 3), np.uint8),
            "depth": spaces.Box(0.0, ZFAR_M, (v, h, w), np.float32),
            "pose": spaces.Box(-POSE_LIMIT, POSE_LIMIT, (3,), np.float64),
            "odometry": spaces.Box(-POSE_LIMIT, POSE_LIMIT, (3,), np.float64),
        }
        if semantic:
            obs["semantic"] = spaces.Box(0, np.iinfo(np.int32).max, (v, h, w), np.int32)
        self.observation_space = spaces.Dict(obs)
        self.action_space = action_space(self._rig)
        self._obs: Observation | None = None
        self._decisions = 0
        self._geo = math.inf

    def _make_sim(self, scene: Scene | str) -> Simulator:
        return Simulator(scene if isinstance(scene, Scene) else get_scene(scene),
                         agent=self._agent, rig=self._rig, shadows=self._shadows,
                         controller=self._controller_cfg)

    @property
    def model(self):
        """The underlying ``mujoco.MjModel``."""
        return self.sim.model

    @property
    def data(self):
        """The underlying ``mujoco.MjData``."""
        return self.sim.data

    @property
    def task(self) -> NavTask | None:
        """The current episode's task."""
        return self._task

    def _sample_task(self) -> NavTask:
        nav = self.sim.navmap
        comp = nav.largest_component()
        rng = self.np_random
        for _ in range(100):
            a = nav.sample_navigable(rng, component=comp)
            b = nav.sample_navigable(rng, component=comp)
            if nav.geodesic(a, b) >= 2.0:
                break
        yaw = float(rng.uniform(-math.pi, math.pi))
        return NavTask(start=(float(a[0]), float(a[1])), start_yaw=yaw,
                       goal=(float(b[0]), float(b[1]), 0.0), episode_id="sampled")

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        """Start an episode: ``options`` may carry ``scene`` (id, path or Scene) and ``task``."""
        super().reset(seed=seed)
        options = options or {}
        if "scene" in options:
            new = options["scene"]
            new_id = new.scene_id if isinstance(new, Scene) else str(new)
            if new_id != self.sim.scene.scene_id:
                self.sim.close()
                self.sim = self._make_sim(new)
        task = options.get("task")
        if isinstance(task, dict):
            task = NavTask(**task)
        if task is None and "scene" not in options:
            task = self._fixed_task
        self._task = task or self._sample_task()
        self.sim.set_pose(self._task.start[0], self._task.start[1], self._task.start_yaw)
        self._decisions = 0
        self._geo = self._geodesic_to_goal()
        self._obs = self._observe()
        return self._obs_dict(), self._info(None, None)

    def step(self, action: Any):
        """Execute one decision; invalid actions become a documented no-op (see module doc)."""
        if self._obs is None:
            raise RuntimeError("call reset() before step()")
        self._decisions += 1
        invalid: str | None = None
        outcome: ActionOutcome | None = None
        terminated = False
        reward = 0.0
        lifted = None
        try:
            act = parse_action(action, self._rig)
            if isinstance(act, StopAction) or (isinstance(act, AtomicAction) and act.action == 0):
                terminated = True
                x, y, _ = self.sim.pose()
                outcome = ActionOutcome(status="stop", trajectory=[(x, y, 0.0)])
            elif isinstance(act, PointAction):
                lifted = self.sim.pixel_to_world(act.view, act.u, act.v,
                                                 depth_noise=self.depth_noise)
                outcome = self.sim.go_to(lifted)
            elif isinstance(act, AtomicAction):
                outcome = self.sim.atomic(act.action)
            elif isinstance(act, WaypointAction):
                outcome = self.sim.waypoint(act.distance, act.heading)
        except InvalidActionError as e:
            invalid = str(e)
        if invalid is None:
            geo = self._geodesic_to_goal()
            reward = (self._geo - geo) if math.isfinite(geo) and math.isfinite(self._geo) else 0.0
            self._geo = geo
            if terminated and geo < SUCCESS_DISTANCE:
                reward += SUCCESS_BONUS
            if not terminated:
                self._obs = self._observe()
        truncated = not terminated and self._decisions >= self.max_decisions
        info = self._info(outcome, invalid)
        info["lifted"] = None if lifted is None else [round(float(c), 4) for c in lifted]
        if terminated:
            info["success"] = bool(self._geo < SUCCESS_DISTANCE)
        return self._obs_dict(), float(reward), terminated, truncated, info

    def _observe(self) -> Observation:
        """Render, or (``render_images=False``, for blind policies) only capture poses."""
        if self.render_images:
            return self.sim.observe(semantic=self._semantic)
        return self.sim.observe_poses(semantic=self._semantic)

    def _geodesic_to_goal(self) -> float:
        """Field distance to the goal: exact in line of sight, ≤ ~3 % high behind corners.

        Cheap enough for every step's reward and info; the harness scores with exact values.
        """
        x, y, _ = self.sim.pose()
        nav = self.sim.navmap
        try:
            field = nav.distance_field(np.array(self._task.goal[:2]))
        except ValueError:
            return math.inf
        return float(field.value(np.array([x, y])))

    def _obs_dict(self) -> dict[str, np.ndarray]:
        o = self._obs
        x, y, yaw = o.pose
        sx, sy = self._task.start
        c, s = math.cos(self._task.start_yaw), math.sin(self._task.start_yaw)
        dx, dy = x - sx, y - sy
        dyaw = (yaw - self._task.start_yaw + math.pi) % (2 * math.pi) - math.pi
        out = {
            "rgb": o.rgb,
            "depth": np.where(np.isfinite(o.depth), o.depth, np.float32(0.0)),
            "pose": np.array([x, y, yaw], dtype=np.float64),
            "odometry": np.array([c * dx + s * dy, -s * dx + c * dy, dyaw], dtype=np.float64),
        }
        if self._semantic:
            out["semantic"] = o.semantic
        return out

    def _info(self, outcome: ActionOutcome | None, invalid: str | None) -> dict[str, Any]:
        return {
            "intrinsics": self._obs.intrinsics,
            "cam_to_world": self._obs.cam_to_world,
            "geodesic_to_goal": self._geo,
            "outcome": None if outcome is None else outcome.to_json(),
            "invalid_action": invalid,
            "decisions": self._decisions,
            "episode_id": self._task.episode_id,
        }

    def get_state(self) -> tuple[Any, ...]:
        """Snapshot for branching rollouts (Two-Level GRPO): restore with :meth:`set_state`."""
        return (self.sim.get_state(), self._task, self._decisions, self._geo, self._obs,
                self.np_random.bit_generator.state)

    def set_state(self, state: tuple[Any, ...]) -> None:
        """Restore a snapshot from :meth:`get_state` (next observation/outcome identical)."""
        sim_state, self._task, self._decisions, self._geo, self._obs, rng = state
        self.sim.set_state(sim_state)
        self.sim.last_obs = self._obs
        self.np_random.bit_generator.state = rng

    def render(self) -> np.ndarray | None:
        """``rgb_array``: all views side by side (H, V·W, 3)."""
        if self.render_mode != "rgb_array" or self._obs is None:
            return None
        return np.concatenate(list(self._obs.rgb), axis=1)

    def close(self) -> None:
        """Free rendering resources."""
        if getattr(self, "sim", None) is not None:
            self.sim.close()
