"""The action vocabulary of a pointing VLN agent, as typed values and as a Gymnasium space.

A policy may use any of the three families the paper compares, step by step:

* :class:`PointAction` — pick a view and a pixel; the pixel is lifted with depth (TAMP-Nav);
* :class:`AtomicAction` — VLN-CE's STOP / FORWARD 0.25 m / TURN LEFT 15° / TURN RIGHT 15°;
* :class:`WaypointAction` — a metric waypoint (distance, heading relative to the agent);
* :class:`StopAction` — end the episode (declare arrival).

The Gymnasium action space is a Dict whose ``kind`` selects the family; :func:`parse_action`
turns either form into a typed action or raises :class:`InvalidActionError` saying why. In
the Dict form ``pixel`` is (u, v) as MultiDiscrete([W, H]) and ``waypoint`` is normalised to
[−1, 1]² (Gymnasium's recommendation): distance = (w₀ + 1)/2 · 5 m, heading = w₁ · π.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from gymnasium import spaces

from tampnav_bench.errors import InvalidActionError
from tampnav_bench.sim.rig import CameraRig

KIND_STOP, KIND_POINT, KIND_ATOMIC, KIND_WAYPOINT = 0, 1, 2, 3
MAX_WAYPOINT_DISTANCE = 5.0


@dataclass(frozen=True)
class StopAction:
    """Declare arrival; ends the episode."""


@dataclass(frozen=True)
class PointAction:
    """Go to where pixel (u, v) of ``view`` is (column u, row v, OpenCV pixel centres)."""

    view: int | str
    u: float
    v: float


@dataclass(frozen=True)
class AtomicAction:
    """VLN-CE atomic action: 0 STOP, 1 FORWARD, 2 TURN LEFT, 3 TURN RIGHT."""

    action: int


@dataclass(frozen=True)
class WaypointAction:
    """Go ``distance`` metres towards ``heading`` radians (counter-clockwise from ahead)."""

    distance: float
    heading: float


Action = StopAction | PointAction | AtomicAction | WaypointAction


@dataclass(frozen=True)
class InvalidAction:
    """A decision known to be invalid before it reaches the env.

    E.g. a policy returned no ``PolicyOutput``: a documented no-op that counts as a decision.
    """

    reason: str


def action_space(rig: CameraRig) -> spaces.Dict:
    """The Gymnasium Dict space covering every action family for ``rig``."""
    return spaces.Dict(
        {
            "kind": spaces.Discrete(4),
            "view": spaces.Discrete(rig.n_views),
            "pixel": spaces.MultiDiscrete([rig.width, rig.height]),
            "atomic": spaces.Discrete(4),
            "waypoint": spaces.Box(-1.0, 1.0, shape=(2,), dtype=np.float32),
        }
    )


def parse_action(action: Any, rig: CameraRig) -> Action:
    """Typed action from a typed value or the Dict-space form; InvalidActionError otherwise."""
    if isinstance(action, StopAction | AtomicAction | WaypointAction):
        return action
    if isinstance(action, InvalidAction):
        raise InvalidActionError(action.reason)
    if isinstance(action, PointAction):
        _check_pixel(action.view, action.u, action.v, rig)
        return action
    if not isinstance(action, dict):
        raise InvalidActionError(f"action must be a typed action or a dict, got {type(action)}")
    try:
        kind = int(action["kind"])
    except (KeyError, TypeError, ValueError) as e:
        raise InvalidActionError(f"action dict needs an integer 'kind' 0..3 ({e})") from e
    try:
        if kind == KIND_STOP:
            return StopAction()
        if kind == KIND_POINT:
            px = np.asarray(action["pixel"], dtype=float).reshape(-1)
            if px.shape != (2,):
                raise InvalidActionError(f"'pixel' must hold 2 numbers, got {action['pixel']!r}")
            a = PointAction(view=_view(action["view"]), u=float(px[0]), v=float(px[1]))
            _check_pixel(a.view, a.u, a.v, rig)
            return a
        if kind == KIND_ATOMIC:
            return AtomicAction(int(action["atomic"]))
        if kind == KIND_WAYPOINT:
            w = np.asarray(action["waypoint"], dtype=float).reshape(-1)
            if w.shape != (2,) or not np.all(np.isfinite(w)) or np.any(np.abs(w) > 1.0):
                raise InvalidActionError(f"'waypoint' must be 2 numbers in [-1, 1], got {w!r}")
            return WaypointAction((w[0] + 1) / 2 * MAX_WAYPOINT_DISTANCE, w[1] * math.pi)
    except KeyError as e:
        raise InvalidActionError(f"action of kind {kind} lacks field {e}") from e
    raise InvalidActionError(f"unknown action kind {kind}: expected 0 STOP, 1 POINT, 2 ATOMIC, "
                             f"3 WAYPOINT")


def _view(view: Any) -> int | str:
    if isinstance(view, str):
        return view
    return int(np.asarray(view).item())


def _check_pixel(view: int | str, u: float, v: float, rig: CameraRig) -> None:
    try:
        rig.view_index(view)
    except ValueError as e:
        raise InvalidActionError(str(e)) from e
    for name, val, hi in (("u", u, rig.width - 1), ("v", v, rig.height - 1)):
        if isinstance(val, bool) or not isinstance(val, int | float | np.integer | np.floating):
            raise InvalidActionError(f"pixel {name}={val!r} is not a number")
        if not math.isfinite(float(val)):
            raise InvalidActionError(f"pixel {name}={val} is not finite")
        if not 0 <= float(val) <= hi:
            raise InvalidActionError(f"pixel {name}={val} outside [0, {hi}]")
