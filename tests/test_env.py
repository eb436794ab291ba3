import math
import warnings

import gymnasium as gym
import numpy as np
import pytest

import tampnav_bench  # noqa: F401
from tampnav_bench.envs.actions import KIND_POINT, PointAction, StopAction
from tampnav_bench.envs.tampnav_env import NavTask, TampNavEnv


@pytest.fixture(scope="module")
def env():
    e = gym.make("TampNav-v0")
    yield e
    e.close()


def test_make_with_no_arguments(env):
    obs, info = env.reset(seed=3)
    assert obs["rgb"].shape == (4, 280, 280, 3) and obs["rgb"].dtype == np.uint8
    assert obs["depth"].shape == (4, 280, 280) and obs["depth"].dtype == np.float32
    assert info["intrinsics"].shape == (3, 3)
    assert info["cam_to_world"].shape == (4, 4, 4)
    assert env.observation_space.contains(obs)
    assert env.unwrapped.model.ngeom > 10 and env.unwrapped.data.time >= 0
    assert obs["rgb"].std() > 10, "views look blank"


def test_check_env_passes_without_warnings():
    from gymnasium.utils.env_checker import check_env

    e = TampNavEnv(semantic=True)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(e, skip_render_check=True)
    e.close()


def test_reset_is_seeded(env):
    o1, i1 = env.reset(seed=5)
    o2, i2 = env.reset(seed=5)
    assert np.array_equal(o1["rgb"], o2["rgb"]) and i1["geodesic_to_goal"] == i2["geodesic_to_goal"]
    o3, _ = env.reset(seed=6)
    assert not np.array_equal(o1["pose"], o3["pose"])


@pytest.mark.parametrize(
    "action",
    [
        {"kind": KIND_POINT, "view": 0, "pixel": [300, 10], "atomic": 0, "waypoint": [0, 0]},
        {"kind": KIND_POINT, "view": 9, "pixel": [10, 10], "atomic": 0, "waypoint": [0, 0]},
        {"kind": KIND_POINT, "view": 0, "pixel": [np.nan, 10], "atomic": 0, "waypoint": [0, 0]},
        {"kind": 17},
        "go left",
        PointAction(view="up", u=1, v=1),
    ],
)
def test_invalid_actions_are_a_documented_no_op(env, action):
    obs, _ = env.reset(seed=1)
    obs2, reward, term, trunc, info = env.step(action)
    assert info["invalid_action"], info
    assert reward == 0.0 and not term
    assert np.array_equal(obs["pose"], obs2["pose"])
    assert info["decisions"] == 1


def test_task_through_options_and_stop():
    e = TampNavEnv()
    e.reset(seed=0)
    nav = e.sim.navmap
    start = e.task.start
    task = NavTask(start=start, start_yaw=0.0, goal=(start[0], start[1], 0.0),
                   instruction="stay", episode_id="here")
    obs, info = e.reset(options={"task": task})
    assert info["episode_id"] == "here" and info["geodesic_to_goal"] < 0.1
    assert np.allclose(obs["odometry"], 0.0)
    _, reward, term, _, info = e.step(StopAction())
    assert term and info["success"] and reward >= 5.0
    assert nav is e.sim.navmap
    e.close()


def test_pointing_at_the_floor_moves_there():
    e = TampNavEnv()
    obs, info = e.reset(seed=2)
    depth = obs["depth"][0]
    k = info["intrinsics"]
    # A floor pixel straight ahead, 1–2 m away: the bottom-centre rows hit the floor.
    u = 139
    cands = [v for v in range(279, 140, -1)
             if np.isfinite(depth[v, u]) and 1.0 < depth[v, u] < 2.0]
    if not cands:
        pytest.skip("no floor 1-2 m ahead from this start")
    v = cands[0]
    p_cam = depth[v, u] * (np.linalg.inv(k) @ np.array([u, v, 1.0]))
    target = info["cam_to_world"][0][:3, :3] @ p_cam + info["cam_to_world"][0][:3, 3]
    obs2, _, _, _, info2 = e.step(PointAction(view=0, u=u, v=v))
    assert info2["invalid_action"] is None
    assert info2["outcome"]["status"] == "reached"
    assert math.dist(obs2["pose"][:2], target[:2]) < 0.2
    e.close()
