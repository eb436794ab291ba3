import math

import numpy as np
import pytest

from tampnav_bench.agents.tampnav.instruction import parse_instruction
from tampnav_bench.agents.tampnav.parsing import parse_decision
from tampnav_bench.agents.tampnav.perception import colour_shares
from tampnav_bench.agents.tampnav.policy import TampNavPolicy
from tampnav_bench.envs.actions import PointAction, StopAction
from tampnav_bench.envs.tampnav_env import NavTask, TampNavEnv
from tampnav_bench.envs.task import OdometryFrame
from tampnav_bench.policies.base import EpisodeInfo, PolicyObservation
from tampnav_bench.policies.registry import policy_class
from tampnav_bench.scenes.procgen.furniture import PALETTE

TINY = "house-gen-v1-tiny-s0000"
INSTRUCTION = ("Walk past the pink sofa and leave the living room. Go into the kitchen and "
               "stop next to the yellow fridge.")
TASK = NavTask(start=(4.6, 3.2), start_yaw=math.pi, goal=(2.0, 1.3, 0.0),
               instruction=INSTRUCTION, episode_id="tiny-ref")


@pytest.fixture(scope="module")
def env():
    e = TampNavEnv(TINY, semantic=True)
    yield e
    e.close()


def run(env, seed=0, max_steps=20, task=TASK, **kw):
    """One episode the way the harness runs it; returns outputs, env infos, final geodesic."""
    policy = TampNavPolicy(**kw)
    obs, info = env.reset(seed=seed, options={"task": task})
    policy.reset(EpisodeInfo(task.episode_id, TINY, task.instruction), seed)
    to_odom = OdometryFrame(task.start, task.start_yaw).matrix
    outs, infos, last = [], [], None
    for step in range(max_steps):
        cam = np.einsum("ij,vjk->vik", to_odom, info["cam_to_world"])
        pobs = PolicyObservation(
            step=step, odometry=obs["odometry"], elapsed=float(env.sim.data.time),
            view_names=env.sim.rig.view_names, intrinsics=info["intrinsics"],
            cam_to_odom=cam, rgb=obs["rgb"], depth=obs["depth"], semantic=obs["semantic"],
            last_outcome=last)
        out = policy.act(pobs)
        outs.append(out)
        obs, _, terminated, _, info = env.step(out.action)
        infos.append(info)
        o = info["outcome"]
        last = None if o is None else {"status": o["status"], "collisions": o["collisions"]}
        if terminated:
            break
    return outs, infos, info["geodesic_to_goal"]


def test_registered_and_requires_semantic_views():
    cls = policy_class("tampnav")
    assert cls is TampNavPolicy and cls.requires == {"rgb", "depth", "semantic"}
    assert TampNavPolicy().requires == {"rgb", "depth", "semantic"}
    cfg = TampNavPolicy.describe_config(reasoning="dense")
    assert cfg["reasoning"] == "dense" and cfg["backend_config"]["name"] == "reference"
    assert cfg["prompt"]["version"] == "tampnav-prompt-v1" and cfg["sti"] == "sti-text-v1"
    with pytest.raises(ValueError):
        TampNavPolicy(model="gpt")
    with pytest.raises(ValueError):
        TampNavPolicy(memory="everything")


def test_instruction_becomes_ordered_subgoals():
    plan = parse_instruction("You begin in the lounge. The red coffee table is in front of you. "
                             "Turn left and pass the black sofa on your right. Exit the lounge "
                             "through the doorway ahead. After that, take a left into the "
                             "kitchen, and then stop when you reach the plant in the blue pot.")
    assert plan.start_room == "living_room" and plan.facing == ("coffee_table", "red")
    got = [(g.kind, g.category or g.room, g.colour, g.turn, g.side, g.final)
           for g in plan.subgoals]
    assert got == [("landmark", "sofa", "black", "left", "right", False),
                   ("exit", "living_room", None, None, None, False),
                   ("room", "kitchen", None, "left", None, False),
                   ("landmark", "plant", "blue", None, None, True)]
    only_room = parse_instruction("Turn around, then stop just inside the hallway.")
    assert [(g.kind, g.room, g.turn, g.final) for g in only_room.subgoals] == [
        ("room", "hallway", "around", True)]
    assert parse_instruction("Go.").subgoals[0].final


def test_palette_colours_are_recognised_under_shading():
    for name, rgb in PALETTE.items():
        for shade in (0.55, 1.0):
            px = np.clip(np.array(rgb) * shade * 255, 0, 255).astype(np.uint8)[None]
            top = next(iter(colour_shares(px)))
            if name in ("white", "grey", "black") and shade != 1.0:
                continue  # brightness alone separates them; shading may shift them
            assert top == name, (name, shade, top)


def test_reference_episode_is_valid_reasoned_and_reaches_the_fridge(env):
    outs, infos, geo = run(env)
    assert isinstance(outs[-1].action, StopAction), "it stops by itself"
    assert geo < 3.0, f"ends {geo:.2f} m from the goal"
    for out, info in zip(outs, infos):
        assert out.extra["format_ok"] and out.extra["fallback"] is None
        assert info["invalid_action"] is None
        assert out.extra["prompt_tokens"] <= 4096
        a = out.action
        if isinstance(a, PointAction):
            assert a.view in ("front", "left", "back", "right")
            assert 0 <= a.u <= 279 and 0 <= a.v <= 279
        # Its own answer passes the same strict parser.
        parse_decision(out.extra["raw"], ("front", "left", "back", "right"), 280, 280)
    reasoned = [o for o in outs if o.reasoned]
    assert reasoned and reasoned[0] is outs[0]
    text = reasoned[0].reasoning
    assert text.startswith("I see ") and "a pink sofa in the front view" in text
    assert "Progress: start; reached the pink sofa" in text and "Current sub-goal" in text
    assert "fridge" in outs[-1].reasoning and "m away" in outs[-1].reasoning
    if len(outs) > 1:
        assert outs[-1].extra["memory"]["anchors"], "anchors enter the memory"


def test_same_seed_same_decisions(env):
    a, _, _ = run(env, seed=3)
    b, _, _ = run(env, seed=3)
    assert [o.action for o in a] == [o.action for o in b]
    assert [o.reasoning for o in a] == [o.reasoning for o in b]


@pytest.mark.parametrize("mode", ["never", "dense", "fixed"])
def test_reasoning_modes(env, mode):
    outs, _, _ = run(env, reasoning=mode, fixed_interval=2, memory="no-sti")
    flags = [o.reasoned for o in outs]
    if mode == "never":
        assert not any(flags)
    elif mode == "dense":
        assert all(flags)
    else:
        assert flags == [t % 2 == 0 for t in range(len(outs))]
    assert all(o.extra["think_violation"] is None for o in outs)


LOST = ("Walk past the blue bathtub. Walk past the green bed. Walk past the white toilet. "
        "Stop next to the yellow fridge.")


@pytest.mark.parametrize("mode", ["auto", "dense", "fixed", "never"])
def test_only_reasoning_steps_change_the_plan(env, mode):
    """Rule 5: re-plans from memory need a reasoning step; auto defers none.

    The tiny house has no bathtub, bed or toilet, so the first sub-goal can only be given up
    (a re-plan from memory: unseen for three decisions); the fridge is then skipped to.
    """
    task = TASK.__class__(**{**TASK.__dict__, "instruction": LOST, "episode_id": "tiny-lost"})
    outs, _, geo = run(env, reasoning=mode, fixed_interval=4, task=task)
    infos = [o.extra["backend"] for o in outs]
    for o, b in zip(outs, infos):
        if not o.reasoned:
            assert all(e.startswith(("start", "reached", "skip to")) for e in b["events"]), b
        else:
            assert b["deferred"] == []
    deferred = [e for b in infos for e in b["deferred"]]
    gave_up = [e for b in infos for e in b["events"] if e.startswith("gave up")]
    if mode in ("auto", "dense"):
        assert not deferred and gave_up == ["gave up on the blue bathtub"]
        assert isinstance(outs[-1].action, StopAction) and geo < 1.0
    elif mode == "never":
        assert set(deferred) == {"gave up on the blue bathtub"} and not gave_up
        assert not isinstance(outs[-1].action, StopAction), "it searches for the bathtub"
    else:
        assert deferred and gave_up == ["gave up on the blue bathtub"]
        first = next(i for i, b in enumerate(infos) if b["deferred"])
        done = next(i for i, b in enumerate(infos) if "gave up on the blue bathtub" in b["events"])
        assert outs[done].reasoned and done > first and done % 4 == 0
