import math

import numpy as np
import pytest

from tampnav_bench.agents.tampnav.memory import (
    DROP_ORDER,
    AnchorTrajectoryMemory,
    uniform_sample,
)
from tampnav_bench.agents.tampnav.sti import TextSTIEncoder, parse_sti, yaw_degrees
from tampnav_bench.agents.tampnav.tokens import TokenCosts

NAMES = ("front", "left", "back", "right")


def views(step: int) -> np.ndarray:
    """Four 56×56 views (4 tokens each) filled with the step number."""
    return np.full((4, 56, 56, 3), step, dtype=np.uint8)


def trajectory(mode: str, thinks: set[int], n: int = 10, **kw) -> AnchorTrajectoryMemory:
    mem = AnchorTrajectoryMemory(mode, **kw)
    for t in range(n):
        mem.add(t, (0.5 * t, 0.1 * t, math.radians(10 * t)), views(t), NAMES,
                f"reasoning at step {t}" if t in thinks else None)
    return mem


BIG = 10**6


def test_sti_text_form_and_roundtrip():
    enc = TextSTIEncoder()
    assert enc.encode(12, (3.41, -0.52, math.radians(87))) == "<sti t=12 x=3.41 y=-0.52 yaw=87>"
    assert enc.encode(0, (-0.001, 0.0, 0.0)) == "<sti t=0 x=0.00 y=0.00 yaw=0>"
    assert yaw_degrees(math.pi) == 180 and yaw_degrees(-math.pi) == 180
    assert yaw_degrees(math.radians(-90)) == -90 and yaw_degrees(math.radians(270)) == -90
    assert parse_sti("a <sti t=3 x=1.50 y=-2.00 yaw=-45> b") == [(3, 1.5, -2.0, -45)]
    assert enc.tokens(enc.encode(12, (3.41, -0.52, 1.5)), TokenCosts()) == 8


def test_token_cost_model():
    c = TokenCosts()
    assert c.image(280, 280) == 100 and c.image(56, 56) == 4 and c.image(57, 56) == 6
    assert c.text("") == 0 and c.text("abcd") == 1 and c.text("abcde") == 2


def test_uniform_sample_is_stratified():
    assert uniform_sample(5, 2) == [1, 3]
    assert uniform_sample(10, 3) == [1, 5, 8]
    assert uniform_sample(2, 2) == [0, 1] and uniform_sample(1, 2) == [0]
    assert uniform_sample(4, 0) == []


def test_at_mem_anchors_stream_and_working_memory():
    mem = trajectory("at-mem", {0, 4, 7})
    ctx = mem.context(10, BIG)
    assert ctx.steps("anchor") == (0, 4, 7)
    assert ctx.steps("working") == (8, 9)
    assert ctx.steps("sti") == (1, 2, 3, 5, 6)
    assert ctx.image_steps == (0, 4, 7, 8, 9)
    assert ctx.sti_steps == tuple(range(10))
    assert ctx.steps() == tuple(range(10)), "chronological"
    anchor = ctx.items[4]
    assert anchor.kind == "anchor" and anchor.reasoning == "reasoning at step 4"
    assert "<sti t=4 x=2.00 y=0.40 yaw=40>" in anchor.text and "Progress:" in anchor.text
    assert len(anchor.images) == 4 and anchor.view_names == NAMES
    assert ctx.items[1].text == "<sti t=1 x=0.50 y=0.10 yaw=10>"
    assert ctx.n_images == 5 * 4 and ctx.dropped == dict.fromkeys(DROP_ORDER, 0)


def test_working_memory_samples_two_frames_since_the_last_anchor():
    mem = trajectory("at-mem", {0, 4})
    ctx = mem.context(10, BIG)
    assert ctx.steps("working") == (6, 8)  # 2 of the 5 steps 5..9
    assert ctx.steps("sti") == (1, 2, 3, 5, 7, 9)
    no_anchor = trajectory("at-mem", set())
    assert no_anchor.context(10, BIG).steps("working") == (2, 7)
    assert no_anchor.context(1, BIG).steps("working") == (0,)
    assert no_anchor.context(0, BIG).items == ()


def test_frames_before_an_anchor_are_forgotten():
    mem = trajectory("at-mem", {0, 4, 7})
    kept = {r.step for r in mem.records if r.views}
    assert kept == {0, 4, 7, 8, 9}
    full = trajectory("full", {0, 4, 7})
    assert all(r.views for r in full.records)


def test_no_sti_mode_has_no_indicators():
    ctx = trajectory("no-sti", {0, 4, 7}).context(10, BIG)
    assert ctx.steps("anchor") == (0, 4, 7) and ctx.steps("working") == (8, 9)
    assert ctx.steps("sti") == () and ctx.sti_steps == ()
    assert all("<sti" not in i.text for i in ctx.items)
    assert [i.text.split("]")[0] for i in ctx.items] == ["[anchor"] * 3 + ["[recent frame"] * 2
    assert ctx.items[0].reasoning == "reasoning at step 0"


def frame_cost(mem: AnchorTrajectoryMemory) -> int:
    return mem.context(10, BIG).items[0].tokens


@pytest.mark.parametrize("mode,expected", [("full", (7, 8, 9)), ("uniform", (1, 5, 8))])
def test_frame_baselines_fit_the_budget(mode, expected):
    mem = trajectory(mode, {0, 4, 7})
    everything = mem.context(10, BIG)
    assert everything.steps("frame") == tuple(range(10)) and everything.sti_steps == ()
    assert all(i.reasoning is None for i in everything.items)
    cost = frame_cost(mem)
    assert cost == 4 * 4 + TokenCosts().text(everything.items[0].text)
    for budget in (3 * cost, 4 * cost - 1):
        ctx = mem.context(10, budget)
        assert ctx.steps("frame") == expected and ctx.tokens <= budget
        assert ctx.dropped == {"frames": 7}
    assert mem.context(10, cost - 1).items == ()


def test_at_mem_drop_order_under_shrinking_budgets():
    mem = trajectory("at-mem", {0, 4, 7})
    total = mem.context(10, BIG).tokens
    seen_order: list[str] = []
    for budget in range(total, -1, -1):
        ctx = mem.context(10, budget)
        assert ctx.tokens <= budget
        for what in DROP_ORDER:
            if ctx.dropped[what] and what not in seen_order:
                seen_order.append(what)
                # When a kind first goes, every earlier kind is fully spent.
                if what == "sti":
                    assert ctx.dropped["anchor_images"] == 3
                if what == "working":
                    assert ctx.dropped["sti"] == 5
                if what == "anchor_progress":
                    assert ctx.dropped["working"] == 2
                if what == "anchor":
                    assert ctx.dropped["anchor_progress"] == 3
    assert seen_order == list(DROP_ORDER)
    assert mem.context(10, 0).items == ()


def test_at_mem_first_drop_is_the_oldest_anchor_images():
    mem = trajectory("at-mem", {0, 4, 7})
    total = mem.context(10, BIG).tokens
    ctx = mem.context(10, total - 1)
    assert ctx.dropped["anchor_images"] == 1 and sum(ctx.dropped.values()) == 1
    assert ctx.image_steps == (4, 7, 8, 9)
    assert ctx.steps("anchor") == (0, 4, 7), "the anchor stays, without images"
    assert ctx.items[0].reasoning == "reasoning at step 0" and ctx.items[0].images == ()


def test_memory_views_subset_and_validation():
    mem = trajectory("at-mem", {0}, memory_views=("front",))
    ctx = mem.context(10, BIG)
    assert all(len(i.images) in (0, 1) for i in ctx.items)
    assert ctx.items[0].view_names == ("front",)
    with pytest.raises(ValueError):
        AnchorTrajectoryMemory("everything")
    with pytest.raises(ValueError):
        mem.add(3, (0, 0, 0), views(3), NAMES)
