"""One episode: reset the environment on an episode, loop policy ↔ environment, score it.

Failures stay local: a policy that raises or hangs past ``step_timeout`` fails the episode
(with the reason); an invalid action fails that step (recorded) and the episode goes on. The
record carries every metric, the executed trajectory and one entry per decision.
"""

from __future__ import annotations

import math
import threading
import time
import traceback
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np

from tampnav_bench.envs.actions import (
    AtomicAction,
    PointAction,
    StopAction,
    WaypointAction,
)
from tampnav_bench.envs.tampnav_env import NavTask, TampNavEnv
from tampnav_bench.episodes.schema import Episode
from tampnav_bench.harness.config import RunConfig, episode_rngs
from tampnav_bench.policies.base import (
    EpisodeInfo,
    Policy,
    PolicyObservation,
    PolicyOutput,
    PrivilegedInfo,
)
from tampnav_bench.sim.controller import FORWARD_STEP, TURN_ANGLE

#: Field values (m) for which metrics recompute the exact geodesic: the field over-reads by at
#: most ~3 %, so outside this band it cannot flip a 3.0 m threshold.
EXACT_GEODESIC_BAND = (2.85, 3.25)


class EpisodeObserver(Protocol):
    """Hook for side outputs of an episode (recordings); never changes results."""

    def on_reset(self, env: TampNavEnv, episode: Episode, obs: dict, info: dict) -> None:
        """Called after the environment is reset on ``episode``."""

    def on_step(self, env: TampNavEnv, decision: dict, obs: dict, info: dict) -> None:
        """Called after every decision with its record and the new observation."""

    def on_end(self, env: TampNavEnv, record: dict) -> None:
        """Called with the finished episode record."""


class PolicyTimeout(Exception):
    """The policy did not answer within the step timeout."""


@dataclass(frozen=True)
class EpisodeJob:
    """What a worker needs to run one episode."""

    episode: Episode
    split: str
    reference_dense: np.ndarray | None = None
    """Ground-truth locations (MuJoCo frame, 0.25 m spacing) when the split has them."""


def call_with_timeout(fn, arg, timeout: float):
    """Run ``fn(arg)`` in a daemon thread; raise PolicyTimeout after ``timeout`` seconds."""
    box: dict[str, Any] = {}

    def target() -> None:
        try:
            box["out"] = fn(arg)
        except BaseException as e:  # noqa: BLE001 - re-raised in the caller's thread
            box["err"] = e

    t = threading.Thread(target=target, daemon=True)
    t.start()
    t.join(timeout)
    if t.is_alive():
        raise PolicyTimeout(f"policy step took longer than {timeout:g} s")
    if "err" in box:
        raise box["err"]
    return box["out"]


def odom_transform(start_xy: tuple[float, float], start_yaw: float) -> np.ndarray:
    """4×4 world → odometry frame (start pose at the origin, x ahead, y left)."""
    c, s = math.cos(start_yaw), math.sin(start_yaw)
    t = np.eye(4)
    t[:2, :2] = [[c, s], [-s, c]]
    t[:2, 3] = -t[:2, :2] @ np.asarray(start_xy, dtype=float)
    return t


def atomic_equivalent(outcome: dict[str, Any] | None, kind: str) -> int:
    """How many VLN-CE atomic actions the executed motion amounts to."""
    if outcome is None:
        return 1
    if kind == "atomic" or kind == "stop":
        return 1
    fwd = math.ceil(outcome["path_length"] / FORWARD_STEP - 1e-6)
    turn = math.ceil(outcome["turned"] / TURN_ANGLE - 1e-6)
    return max(1, fwd + turn)


def _describe(act: Any) -> dict[str, Any]:
    if isinstance(act, PointAction):
        return {"kind": "point", "view": act.view, "pixel": [act.u, act.v]}
    if isinstance(act, AtomicAction):
        return {"kind": "atomic" if act.action else "stop", "atomic": act.action}
    if isinstance(act, WaypointAction):
        return {"kind": "waypoint", "waypoint": [act.distance, act.heading]}
    if isinstance(act, StopAction):
        return {"kind": "stop"}
    return {"kind": "invalid", "repr": repr(act)[:200]}


def policy_observation(env: TampNavEnv, step: int, obs: dict[str, Any], info: dict[str, Any],
                       to_odom: np.ndarray, last_outcome: dict[str, Any] | None,
                       requires: frozenset[str] | set[str]) -> PolicyObservation:
    """What a policy sees at one decision, in the episode's odometry frame.

    Images only if the policy ``requires`` them, the privileged channel only for oracles.
    """
    x, y, _ = obs["pose"]
    task = env.task
    needs_images = bool({"rgb", "depth", "semantic"} & set(requires))
    priv = None
    if "privileged" in requires:
        nav = env.sim.navmap
        try:
            path = nav.distance_field(np.array(task.goal[:2])).path_from(
                np.array([x, y]), tighten=False)
        except ValueError:
            path = None
        pts = np.zeros((0, 3)) if path is None else np.column_stack(
            [path, np.zeros(len(path))])
        hom = np.column_stack([pts, np.ones(len(pts))])
        goal_h = np.array([*task.goal, 1.0])
        priv = PrivilegedInfo(goal=(to_odom @ goal_h)[:3], path=(hom @ to_odom.T)[:, :3],
                              geodesic_to_goal=float(info["geodesic_to_goal"]))
    return PolicyObservation(
        step=step, odometry=np.array(obs["odometry"], dtype=float),
        elapsed=float(env.sim.data.time), view_names=env.sim.rig.view_names,
        intrinsics=info["intrinsics"],
        cam_to_odom=np.einsum("ij,vjk->vik", to_odom, info["cam_to_world"]),
        rgb=obs["rgb"] if needs_images else None,
        depth=obs["depth"] if needs_images else None,
        semantic=obs.get("semantic") if "semantic" in requires else None,
        privileged=priv, last_outcome=last_outcome,
    )


class EpisodeRunner:
    """Runs episodes for one policy in one process, reusing the environment across scenes."""

    def __init__(self, cfg: RunConfig, policy_factory,
                 observer: EpisodeObserver | None = None) -> None:
        self.cfg = cfg
        self.policy_factory = policy_factory
        self.observer = observer
        self.policy: Policy = policy_factory()
        self.env: TampNavEnv | None = None
        needs = getattr(self.policy, "requires", frozenset())
        self.needs_images = bool({"rgb", "depth", "semantic"} & set(needs))
        self.needs_semantic = "semantic" in needs

    def _env(self, scene_id: str) -> TampNavEnv:
        if self.env is None:
            self.env = TampNavEnv(scene_id, rig=self.cfg.rig, semantic=self.needs_semantic,
                                  max_decisions=self.cfg.max_decisions + self.cfg.max_atomic_steps,
                                  render_images=self.needs_images)
        return self.env

    def __call__(self, job: EpisodeJob) -> dict[str, Any]:
        """Executor entry point: run one job."""
        return self.run(job)

    def close(self) -> None:
        """Free the environment."""
        if self.env is not None:
            self.env.close()

    def run(self, job: EpisodeJob) -> dict[str, Any]:
        """Run one episode and return its record (never raises for policy failures)."""
        t_start = time.perf_counter()
        ep = job.episode
        cfg = self.cfg
        policy_seed, noise_rng = episode_rngs(cfg.seed, ep.episode_id)
        start = ep.start_xyz_mj
        # A test-split episode has no goal: the env gets the start as a stand-in (only its
        # reward and privileged channel use it), nothing is scored, oracles are refused below.
        goal = ep.goal_xyz_mj if ep.has_goal else start
        task = NavTask(start=(float(start[0]), float(start[1])), start_yaw=ep.start_yaw_mj,
                       goal=(float(goal[0]), float(goal[1]), float(goal[2])),
                       instruction=ep.instruction.instruction_text, episode_id=ep.episode_id)
        env = self._env(ep.scene_id)
        if cfg.depth_noise_sigma > 0:
            sigma = cfg.depth_noise_sigma
            env.depth_noise = lambda d: float(d * noise_rng.normal(1.0, sigma))
        else:
            env.depth_noise = None
        obs, info = env.reset(seed=policy_seed, options={"scene": ep.scene_id, "task": task})
        if self.observer is not None:
            self.observer.on_reset(env, ep, obs, info)
        nav = env.sim.navmap
        field = nav.distance_field(np.array(goal[:2])) if ep.has_goal else None
        d0 = float(nav.geodesic(np.array(start[:2]), np.array(goal[:2]))) if ep.has_goal else (
            math.nan)
        to_odom = odom_transform(task.start, task.start_yaw)

        decisions: list[dict[str, Any]] = []
        trajectory: list[list[float]] = [[float(start[0]), float(start[1]), 0.0]]
        stop_called = False
        end_reason = "max_decisions"
        error: str | None = None
        atomic_total = 0
        collisions = 0
        last_outcome = None
        info_pub = EpisodeInfo(episode_id=ep.episode_id, scene_id=ep.scene_id,
                               instruction=ep.instruction.instruction_text,
                               language=ep.instruction.language or "en-US")
        if not ep.has_goal and "privileged" in getattr(self.policy, "requires", ()):
            error, end_reason = "privileged policies need a goal; this episode has none", (
                "no_goal")
        try:
            if error is None:
                call_with_timeout(lambda i: self.policy.reset(i, policy_seed), info_pub,
                                  cfg.step_timeout)
        except PolicyTimeout as e:
            error, end_reason = f"policy reset: {e}", "policy_timeout"
            self.policy = self.policy_factory()
        except Exception as e:  # noqa: BLE001 - a policy bug fails this episode only
            error = f"policy reset raised {type(e).__name__}: {e}"
            end_reason = "policy_error"
        step = 0
        high_level = 0  # pointing/waypoint/invalid decisions; atomic ones count as atomic steps
        while (error is None and high_level < cfg.max_decisions
               and atomic_total < cfg.max_atomic_steps):
            pobs = self._policy_obs(step, obs, info, env, to_odom, last_outcome)
            t0 = time.perf_counter()
            try:
                out = call_with_timeout(self.policy.act, pobs, cfg.step_timeout)
            except PolicyTimeout as e:
                error, end_reason = str(e), "policy_timeout"
                self.policy = self.policy_factory()  # the hung instance is abandoned
                break
            except Exception as e:  # noqa: BLE001
                tb = traceback.format_exception_only(type(e), e)[-1].strip()
                error, end_reason = f"policy raised {tb}", "policy_error"
                break
            latency = time.perf_counter() - t0
            rec: dict[str, Any] = {
                "step": step,
                "policy_latency": round(latency, 6),
                # World pose (x, y, yaw) at which this decision was taken.
                "pose": [round(float(c), 4) for c in obs["pose"]],
            }
            if not isinstance(out, PolicyOutput):
                action: Any = out
                rec.update(kind="invalid", reasoned=False, reasoning=None)
            else:
                action = out.action
                rec.update(_describe(action))
                rec.update(reasoned=bool(out.reasoned), reasoning=out.reasoning)
                if out.extra:
                    rec["extra"] = out.extra
            if not isinstance(out, PolicyOutput):
                obs, _, terminated, _, info = obs, 0.0, False, False, {
                    **info, "invalid_action": f"policy returned {type(out).__name__}, "
                                              f"not PolicyOutput", "outcome": None}
            else:
                obs, _, terminated, _, info = env.step(action)
            outcome = info.get("outcome")
            rec["invalid"] = info.get("invalid_action")
            if outcome is not None:
                rec["status"] = outcome["status"]
                rec["target"] = outcome["target"]
                rec["collisions"] = outcome["collisions"]
                rec["path_length"] = outcome["path_length"]
                rec["sim_time"] = outcome["sim_time"]
                if info.get("lifted") is not None:
                    rec["lifted"] = info["lifted"]
                collisions += outcome["collisions"]
                for p in outcome["trajectory"][1:]:
                    trajectory.append([float(c) for c in p])
            kind = rec.get("kind", "invalid")
            high_level += kind != "atomic"
            atomic_total += atomic_equivalent(outcome, kind)
            decisions.append(rec)
            if self.observer is not None:
                self.observer.on_step(env, rec, obs, info)
            last_outcome = None if outcome is None else {
                "status": outcome["status"], "collisions": outcome["collisions"]}
            step += 1
            if terminated:
                stop_called, end_reason = True, "stop"
                break
        if error is None and not stop_called and atomic_total >= cfg.max_atomic_steps:
            end_reason = "max_atomic_steps"
        elif error is None and not stop_called and high_level >= cfg.max_decisions:
            end_reason = "max_decisions"
        record = self._score(job, env, field, d0, trajectory, decisions, stop_called, end_reason,
                             error, atomic_total, collisions, time.perf_counter() - t_start)
        if self.observer is not None:
            self.observer.on_end(env, record)
        return record

    def _policy_obs(self, step, obs, info, env, to_odom, last_outcome) -> PolicyObservation:
        return policy_observation(env, step, obs, info, to_odom, last_outcome,
                                  getattr(self.policy, "requires", frozenset()))

    def _score(self, job, env, field, d0, trajectory, decisions, stop_called, end_reason, error,
               atomic_total, collisions, wall) -> dict[str, Any]:
        from tampnav_bench.metrics import MetricInput, compute_all
        from tampnav_bench.metrics.geometry import densify

        ep = job.episode
        if not ep.has_goal:
            return self._unscored(job, env, trajectory, decisions, stop_called, end_reason,
                                  error, atomic_total, collisions, wall)
        ref = job.reference_dense if job.reference_dense is not None else densify(
            ep.reference_path_mj)
        traj = np.array(trajectory, dtype=float)
        goal = ep.goal_xyz_mj
        final = traj[-1, :2]
        nav = env.sim.navmap
        goal_xy = np.asarray(goal, dtype=float)[:2]

        def geodesic(p: np.ndarray) -> float:
            # The field is exact in the open and up to ~3 % high behind corners (never low);
            # use the exact path length where it can decide a metric: at the final position
            # (NE, SR) and near the 3 m success threshold (OS).
            p = np.asarray(p, dtype=float)[:2]
            v = float(field.value(p))
            lo, hi = EXACT_GEODESIC_BAND
            if lo <= v <= hi or np.array_equal(p, final):
                return float(nav.geodesic(p, goal_xy))
            return v

        inp = MetricInput(
            trajectory=traj, reference_path=np.asarray(ref, dtype=float),
            goal=np.asarray(goal, dtype=float), stop_called=stop_called,
            decisions=len(decisions), atomic_steps=atomic_total, collisions=collisions,
            reasoned=tuple(bool(d.get("reasoned")) for d in decisions),
            geodesic=geodesic, d0=d0,
        )
        metrics = compute_all(inp)
        return {
            "episode_id": ep.episode_id,
            "scene_id": ep.scene_id,
            "split": job.split,
            "instruction": ep.instruction.instruction_text,
            "metrics": metrics,
            "d0": d0,
            "goal": [float(c) for c in goal],
            "start": [float(c) for c in ep.start_xyz_mj],
            "stop_called": stop_called,
            "end_reason": end_reason,
            "error": error,
            "trajectory": [[round(c, 4) for c in p] for p in trajectory],
            "reference": [[round(float(c), 4) for c in p] for p in ref],
            "decisions": decisions,
            "wall_time": round(wall, 4),
            **_source_fields(ep, env),
        }

    def _unscored(self, job, env, trajectory, decisions, stop_called, end_reason, error,
                  atomic_total, collisions, wall) -> dict[str, Any]:
        """Record of an episode without a goal (test split): no metrics, ``scored`` False."""
        ep = job.episode
        return {
            "episode_id": ep.episode_id, "scene_id": ep.scene_id, "split": job.split,
            "instruction": ep.instruction.instruction_text, "scored": False,
            "metrics": {}, "atomic_steps": atomic_total, "collisions": collisions,
            "start": [float(c) for c in ep.start_xyz_mj], "stop_called": stop_called,
            "end_reason": end_reason, "error": error,
            "trajectory": [[round(c, 4) for c in p] for p in trajectory],
            "decisions": decisions, "wall_time": round(wall, 4), **_source_fields(ep, env),
        }


def _source_fields(ep: Episode, env: TampNavEnv) -> dict[str, Any]:
    """Final pose, and for VLN-CE files the file's scene id and the level's floor height."""
    out: dict[str, Any] = {"final_pose": [round(float(c), 4) for c in env.sim.pose()]}
    if "source_scene_id" in ep.extra:
        out["source_scene_id"] = ep.extra["source_scene_id"]
        out["floor_y"] = ep.extra["floor_y"]
    return out
