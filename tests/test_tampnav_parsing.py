import json

import numpy as np
import pytest

from tampnav_bench.agents.tampnav.memory import AnchorTrajectoryMemory
from tampnav_bench.agents.tampnav.parsing import (
    Decision,
    FormatError,
    decision_schema,
    parse_decision,
)
from tampnav_bench.agents.tampnav.prompts import (
    PROMPT_VERSION,
    THINK_RULES,
    count_tokens,
    describe_prompts,
    render_messages,
    think_policy,
)
from tampnav_bench.agents.tampnav.tokens import TokenCosts

NAMES = ("front", "left", "back", "right")


def parse(text, **kw):
    return parse_decision(text, NAMES, 280, 280, **kw)


@pytest.mark.parametrize("text,expected", [
    ('{"action": "stop"}', Decision("stop")),
    ('  {"action": "stop", "think": "I am next to the red sofa."}\n',
     Decision("stop", think="I am next to the red sofa.")),
    ('{"action": "point", "view": "left", "u": 0, "v": 279}', Decision("point", "left", 0, 279)),
    ('{"think": "door ahead", "v": 200, "u": 140, "view": "front", "action": "point"}',
     Decision("point", "front", 140, 200, "door ahead")),
    ('```json\n{"action": "point", "view": "back", "u": 279, "v": 0}\n```',
     Decision("point", "back", 279, 0)),
    ('<think>The kitchen is behind me.</think>\n{"action": "point", "view": "back", "u": 5, '
     '"v": 250}', Decision("point", "back", 5, 250, "The kitchen is behind me.")),
    ('{"action": "stop", "think": "   "}', Decision("stop")),
])
def test_valid_answers(text, expected):
    assert parse(text) == expected


def test_reasoning_channel_counts_as_think():
    d = parse('{"action": "stop"}', reasoning_text="I see the bed; done.")
    assert d.think == "I see the bed; done."
    with pytest.raises(FormatError, match="twice"):
        parse('{"action": "stop", "think": "x"}', reasoning_text="y")


@pytest.mark.parametrize("text,why", [
    ("go left", "invalid JSON"),
    ("", "empty"),
    ('{"action": "stop"} and then some', "invalid JSON"),
    ('{"action": "stop"}{"action": "stop"}', "invalid JSON"),
    ('["stop"]', "not an object"),
    ('"stop"', "not an object"),
    ('{"view": "front", "u": 1, "v": 1}', "missing field 'action'"),
    ('{"action": "turn_left"}', "'action' must be"),
    ('{"action": "point", "view": "front", "u": 1}', "missing field 'v'"),
    ('{"action": "point", "u": 1, "v": 1}', "missing field 'view'"),
    ('{"action": "point", "view": "front", "u": 1.5, "v": 1}', "'u' must be an integer"),
    ('{"action": "point", "view": "front", "u": 140.0, "v": 1}', "'u' must be an integer"),
    ('{"action": "point", "view": "front", "u": "140", "v": 1}', "'u' must be an integer"),
    ('{"action": "point", "view": "front", "u": true, "v": 1}', "'u' must be an integer"),
    ('{"action": "point", "view": "front", "u": 280, "v": 1}', "u=280 outside"),
    ('{"action": "point", "view": "front", "u": 1, "v": -1}', "v=-1 outside"),
    ('{"action": "point", "view": "front", "u": NaN, "v": 1}', "NaN"),
    ('{"action": "point", "view": "up", "u": 1, "v": 1}', "unknown view 'up'"),
    ('{"action": "point", "view": 0, "u": 1, "v": 1}', "'view' must be a string"),
    ('{"action": "point", "view": "front", "u": 1, "v": 1, "z": 2}', "unexpected field"),
    ('{"action": "stop", "view": "front"}', "unexpected field"),
    ('{"action": "stop", "think": 3}', "'think' must be a string"),
    ('{"action": "stop", "action": "stop"}', "duplicate key"),
    ('<think>a</think>{"action": "stop", "think": "b"}', "twice"),
])
def test_malformed_answers_are_format_failures(text, why):
    with pytest.raises(FormatError, match=why):
        parse(text)


def test_decision_round_trip_and_schema():
    d = Decision("point", "right", 3, 4, "because")
    assert parse(d.dumps()) == d
    assert json.loads(Decision("stop").dumps()) == {"action": "stop"}
    schema = decision_schema(NAMES, 280, 280)
    point = schema["oneOf"][1]["properties"]
    assert point["u"]["maximum"] == 279 and point["view"]["enum"] == list(NAMES)


def test_reasoning_schedules():
    assert [think_policy("fixed", t, 3) for t in range(7)] == [
        "required", "forbidden", "forbidden", "required", "forbidden", "forbidden", "required"]
    assert {think_policy("dense", t) for t in range(5)} == {"required"}
    assert {think_policy("never", t) for t in range(5)} == {"forbidden"}
    assert {think_policy("auto", t) for t in range(5)} == {"optional"}
    with pytest.raises(ValueError):
        think_policy("sometimes", 0)


def test_prompt_has_views_instruction_memory_and_rule():
    mem = AnchorTrajectoryMemory("at-mem")
    v = np.zeros((4, 56, 56, 3), np.uint8)
    mem.add(0, (0.0, 0.0, 0.0), v, NAMES, "I see a red sofa ahead.")
    mem.add(1, (1.0, 0.5, 0.2), v, NAMES)
    mem.add(2, (2.0, 1.0, 0.4), v, NAMES)
    mem.add(3, (2.5, 1.0, 0.4), v, NAMES)
    ctx = mem.context(4, 10**6)
    msgs = render_messages(instruction="Walk past the red sofa and stop at the bed.", step=4,
                           views=v, view_names=NAMES, width=56, height=56, memory=ctx,
                           memory_mode="at-mem", policy="required",
                           current_sti="<sti t=4 x=3.00 y=1.00 yaw=23>")
    system, user = msgs
    for name in NAMES:
        assert name in system.text
    assert '"action": "point"' in system.text and '"action": "stop"' in system.text
    assert "0-55" in system.text and "<sti t=STEP" in system.text
    text = user.text
    assert "Instruction: Walk past the red sofa and stop at the bed." in text
    assert "Progress: I see a red sofa ahead." in text
    assert "<sti t=0 x=0.00 y=0.00 yaw=0>" in text and "<sti t=2 x=2.00 y=1.00 yaw=23>" in text
    assert "<sti t=4 x=3.00 y=1.00 yaw=23>" in text and THINK_RULES["required"] in text
    labels = [p.label for p in user.images]
    assert labels[-4:] == [f"current {n}" for n in NAMES]
    assert len(labels) == 4 + 4 * 3  # anchor 0 and working frames 1, 3
    assert text.index("Memory:") < text.index("Current observation")
    costs = TokenCosts()
    assert count_tokens(msgs, costs) >= ctx.tokens + 4 * costs.image(56, 56)


def test_prompt_version_is_exported():
    d = describe_prompts()
    assert d["version"] == PROMPT_VERSION == "tampnav-prompt-v1" and len(d["sha256"]) == 16
