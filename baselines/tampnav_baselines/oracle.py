"""The pointing oracle: points at the geodesic path a few metres ahead.

It validates the whole pointing chain (pixel → depth lift → snap → plan → follow → metrics)
with ground truth: if it does not succeed almost always, something in that chain is broken.
"""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np

from tampnav_baselines._geometry import (
    floor_mask,
    lift_pixels,
    path_arclength,
    point_along,
    relative_heading,
    visible_points,
)
from tampnav_bench.envs.actions import PointAction, StopAction, WaypointAction
from tampnav_bench.policies.base import EpisodeInfo, PolicyObservation, PolicyOutput

MODES = ("path", "floor", "waypoint")


class OraclePolicy:
    """Privileged pointing baseline (an upper bound for pointing agents).

    Each decision: STOP when the geodesic distance to the goal is below ``stop_distance``;
    otherwise sample the privileged shortest path (odometry frame, on the floor) at arc
    lengths from ``lookahead`` down to ``min_lookahead`` (every ``spacing`` m, the path's end
    included when it is closer), project those points into every view with ``cam_to_odom``
    and K, and point at the farthest one that is *visible*: inside the image, and the
    rendered depth at its pixel agrees with its camera z (not occluded). Among views that
    see it, the pixel nearest the image centre wins.

    Fallbacks, counted in ``PolicyOutput.extra`` (``mode`` per step, ``fallbacks`` so far):

    * ``floor`` — no path point is visible (typically the path turns round a door jamb
      right beside the agent: its next metres lie in the ~1.25 m around the agent that the
      45° downward field of view cannot see, and the rest is behind the jamb): point at the
      visible floor pixel that most shortens the estimated way to the goal (a floor point
      within ``floor_reach`` of the path, see :meth:`_floor_pixel`), if by ``min_progress``;
      not used right after a floor decision that made no progress (no oscillation);
    * ``waypoint`` — no such floor pixel: a :class:`WaypointAction` towards the path point
      ``waypoint_distance`` ahead (not a pointing action; the last resort).
    """

    version: ClassVar[str] = "oracle-v1"
    requires: ClassVar[frozenset[str]] = frozenset({"depth", "privileged"})

    def __init__(
        self,
        lookahead: float = 3.0,
        min_lookahead: float = 0.5,
        spacing: float = 0.25,
        stop_distance: float = 1.5,
        abs_tol: float = 0.08,
        rel_tol: float = 0.03,
        min_progress: float = 0.25,
        floor_reach: float = 0.5,
        waypoint_distance: float = 1.5,
    ) -> None:
        if not 0 < min_lookahead <= lookahead:
            raise ValueError(f"need 0 < min_lookahead <= lookahead, got {min_lookahead}, "
                             f"{lookahead}")
        self.lookahead = float(lookahead)
        self.min_lookahead = float(min_lookahead)
        self.spacing = float(spacing)
        self.stop_distance = float(stop_distance)
        self.abs_tol = float(abs_tol)
        self.rel_tol = float(rel_tol)
        self.min_progress = float(min_progress)
        self.floor_reach = float(floor_reach)
        self.waypoint_distance = float(waypoint_distance)
        self._fallbacks = dict.fromkeys(MODES, 0)
        self._last: tuple[str, float] | None = None

    def reset(self, episode: EpisodeInfo, seed: int) -> None:
        """Start an episode (the oracle is deterministic; the seed is unused)."""
        self._fallbacks = dict.fromkeys(MODES, 0)
        self._last = None

    def _stalled(self, geo: float) -> bool:
        """True when the previous decision was a floor fallback that did not get closer."""
        return (self._last is not None and self._last[0] == "floor"
                and geo > self._last[1] - self.min_progress / 2)

    def _lookaheads(self, total: float) -> np.ndarray:
        top = min(self.lookahead, total)
        s = np.arange(self.lookahead, self.min_lookahead - 1e-9, -self.spacing)
        s = s[s < top - 1e-9]
        return np.concatenate([[top], s])

    def _out(self, action: Any, mode: str, **extra: Any) -> PolicyOutput:
        if mode in self._fallbacks:
            self._fallbacks[mode] += 1
        self._last = (mode, float(extra.get("geodesic", np.nan)))
        info = {"mode": mode, "fallbacks": {m: self._fallbacks[m] for m in MODES[1:]}, **extra}
        return PolicyOutput(action=action, extra=info)

    def act(self, obs: PolicyObservation) -> PolicyOutput:
        """Point at the farthest visible path point (see the class docstring)."""
        priv = obs.privileged
        if priv is None or obs.depth is None:
            raise ValueError("OraclePolicy needs 'privileged' and 'depth' in the observation")
        geo = float(priv.geodesic_to_goal)
        if geo < self.stop_distance:
            return self._out(StopAction(), "stop", geodesic=round(geo, 3))
        path = np.asarray(priv.path, dtype=np.float64)
        if len(path) == 0:  # unreachable from here: head for the goal itself
            path = np.array([[obs.odometry[0], obs.odometry[1], 0.0], np.asarray(priv.goal)[:3]])
        path = np.column_stack([path[:, :2], np.zeros(len(path))])  # the floor
        total = float(path_arclength(path)[-1])
        s = self._lookaheads(total)
        pts = point_along(path, s)
        k = obs.intrinsics
        h, w = obs.depth.shape[1:]
        centre = np.array([(w - 1) / 2, (h - 1) / 2])
        best: tuple[int, float, int, np.ndarray] | None = None  # (index, off-centre, view, px)
        for v in range(len(obs.view_names)):
            vis, pix = visible_points(pts, k, obs.cam_to_odom[v], obs.depth[v],
                                      abs_tol=self.abs_tol, rel_tol=self.rel_tol)
            if not vis.any():
                continue
            i = int(np.argmax(vis))  # the farthest visible lookahead
            off = float(np.linalg.norm(pix[i] - centre))
            if best is None or (i, off) < (best[0], best[1]):
                best = (i, off, v, pix[i])
        if best is not None:
            i, _, v, px = best
            return self._out(PointAction(view=v, u=float(px[0]), v=float(px[1])), "path",
                             geodesic=round(geo, 3), lookahead=round(float(s[i]), 3))
        floor = None if self._stalled(geo) else self._floor_pixel(obs, path, total)
        if floor is not None:
            v, u, row = floor
            return self._out(PointAction(view=v, u=float(u), v=float(row)), "floor",
                             geodesic=round(geo, 3))
        wp = point_along(path, min(self.waypoint_distance, total))
        dist, heading = relative_heading(obs.odometry, wp)
        return self._out(WaypointAction(distance=float(min(dist, 5.0)), heading=heading),
                         "waypoint", geodesic=round(geo, 3))

    def _floor_pixel(
        self, obs: PolicyObservation, path: np.ndarray, total: float, stride: int = 2
    ) -> tuple[int, int, int] | None:
        """The visible floor pixel that most shortens the way to the goal, or None.

        A floor point p within ``floor_reach`` of path point q (arc length s) is estimated
        to be ``|p − q| + (total − s)`` from the goal; the pixel minimising that wins if it
        improves on ``total`` by at least ``min_progress``.
        """
        s = np.arange(0.0, min(total, self.lookahead + 1.0) + 1e-9, 0.1)
        q = point_along(path, s)[:, :2]
        best: tuple[float, int, int, int] | None = None
        k = obs.intrinsics
        for v in range(len(obs.view_names)):
            depth = obs.depth[v][::stride, ::stride]
            mask = floor_mask(depth, _strided_k(k, stride), obs.cam_to_odom[v])
            if not mask.any():
                continue
            rows, cols = np.nonzero(mask)
            pts = lift_pixels(cols * stride, rows * stride, depth[rows, cols], k,
                              obs.cam_to_odom[v])[:, :2]
            d = np.linalg.norm(pts[:, None, :] - q[None, :, :], axis=2)
            est = np.where(d <= self.floor_reach, d + (total - s)[None, :], np.inf).min(axis=1)
            j = int(np.argmin(est))
            if est[j] <= total - self.min_progress and (best is None or est[j] < best[0]):
                best = (float(est[j]), v, int(cols[j] * stride), int(rows[j] * stride))
        return None if best is None else best[1:]


def _strided_k(k: np.ndarray, stride: int) -> np.ndarray:
    """Intrinsics of an image subsampled as ``img[::stride, ::stride]``."""
    if stride == 1:
        return k
    ks = np.array(k, dtype=np.float64)
    ks[0, :] /= stride
    ks[1, :] /= stride
    return ks
