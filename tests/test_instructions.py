"""Generated instructions: lengths, landmarks (exist, named, visible, unambiguous), diversity."""

import math
import re
from collections import Counter

import mujoco
import numpy as np
import pytest

from tampnav_bench.episodes.generate import HouseJob, house_episodes
from tampnav_bench.episodes.instructions import (
    INSTRUCTION_GENERATOR,
    RAY_GROUPS,
    HouseView,
    bbox_targets,
    describe_path,
    identification,
    landmark_phrase,
    render,
    side_of,
    tokenize,
    verify_mentions,
    vocabulary,
)
from tampnav_bench.episodes.stats import sentence_count, word_count
from tampnav_bench.scenes.scene import get_scene

HOUSES = (("house-gen-v1-small-s9100", 9100), ("house-gen-v1-medium-s9101", 9101))


@pytest.fixture(scope="module")
def samples():
    """Per style: (view, raw episode) pairs from a small and a medium house."""
    out = {}
    for style, n in (("r2r", 25), ("rxr", 15)):
        rows = []
        for sid, seed in HOUSES:
            view = HouseView.from_scene(get_scene(sid))
            job = HouseJob(f"test-{style}", style, "val_unseen", seed, sid, n, False)
            rows += [(view, raw) for raw in house_episodes(job)]
        out[style] = rows
    return out


def test_version():
    assert INSTRUCTION_GENERATOR == "instr-gen-v1"


def test_lengths_per_style(samples):
    r2r = [raw["text"] for _, raw in samples["r2r"]]
    rxr = [raw["text"] for _, raw in samples["rxr"]]
    assert all(1 <= sentence_count(t) <= 4 for t in r2r)
    assert 22 <= np.mean([word_count(t) for t in r2r]) <= 38
    assert np.mean([word_count(t) for t in rxr]) >= 70
    assert np.mean([sentence_count(t) for t in rxr]) >= 5
    assert np.mean([word_count(t) for t in rxr]) > 2 * np.mean([word_count(t) for t in r2r])


def test_no_numbers_or_distances(samples):
    for rows in samples.values():
        for _, raw in rows:
            assert not re.search(r"\d|metre|meter|\bfeet\b|\bsteps\b", raw["text"].lower())


def test_vocabulary_covers_every_word(samples):
    vocab = set(vocabulary())
    words = {w for rows in samples.values() for _, raw in rows for w in tokenize(raw["text"])}
    assert words <= vocab, sorted(words - vocab)


def test_mentions_verify(samples):
    for rows in samples.values():
        for view, raw in rows:
            problems = verify_mentions(view, raw["locations"], raw["yaw"], raw["text"],
                                       raw["mentions"])
            assert problems == [], (raw["text"], problems)


def _ray_visible(view, eye_xy, obj) -> bool:
    """Independent re-run of the visibility test with single mj_ray calls."""
    eye = np.array([eye_xy[0], eye_xy[1], 1.25])
    gid = mujoco.mj_name2id(view.model, mujoco.mjtObj.mjOBJ_GEOM, f"inst_{obj.instance_id}_vis")
    hit = np.zeros(1, dtype=np.int32)
    for p in bbox_targets(obj.bbox):
        if mujoco.mj_ray(view.model, view.data, eye, p - eye, RAY_GROUPS, 1, -1, hit) >= 0:
            if hit[0] == gid:
                return True
    return False


def test_landmarks_exist_match_text_visible_unambiguous(samples):
    assert list(RAY_GROUPS) == [1, 0, 1, 0, 0, 0]
    n = 0
    for rows in samples.values():
        for view, raw in rows:
            text = raw["text"].lower()
            for m in raw["mentions"]["landmarks"]:
                obj = view.objects[m["id"]]
                assert obj.category in {o.category for o in view.spec.objects}
                phrase = landmark_phrase(obj.category, obj.colour if m["colour"] else None)
                assert phrase.lower() in text
                if m["colour"]:
                    assert obj.colour in text
                assert _ray_visible(view, raw["locations"][m["at"]], obj)
                same = [o for o in view.spec.objects
                        if o.room == obj.room and o.category == obj.category]
                if m["colour"]:
                    assert sum(o.colour == obj.colour for o in same) == 1
                else:
                    assert len(same) == 1
                n += 1
    assert n > 100


def test_rxr_relative_positions_and_counts(samples):
    texts = [raw["text"] for _, raw in samples["rxr"]]
    assert sum("on your left" in t or "on your right" in t for t in texts) >= len(texts) * 0.8
    sides = [m["side"] for _, raw in samples["rxr"] for m in raw["mentions"]["landmarks"]]
    assert {"left", "right"} <= set(sides)
    ordinals = re.compile(r"\b(first|second|third|fourth|fifth) (door|doorway)")
    assert any(ordinals.search(t) for t in texts)


def test_r2r_start_and_goal_rooms_differ(samples):
    for view, raw in samples["r2r"]:
        a, b = view.rooms_at(np.array([raw["start"][:2], raw["goal"][:2]]))
        assert a >= 0 and b >= 0 and a != b


def test_phrasing_diversity(samples):
    """Distinct openings over 200 renderings of the sampled paths (seeded choices)."""
    for style, rows in samples.items():
        texts = []
        for i in range(200):
            view, raw = rows[i % len(rows)]
            facts = describe_path(view, raw["locations"], raw["yaw"], style)
            texts.append(render(facts, view, style, np.random.default_rng([7, i]))[0])
        openings = Counter(" ".join(t.split()[:4]) for t in texts)
        assert len(openings) >= 40, (style, openings.most_common(5))
        assert len(set(texts)) >= 150


def test_render_is_deterministic(samples):
    view, raw = samples["rxr"][0]
    facts = describe_path(view, raw["locations"], raw["yaw"], "rxr")
    a = render(facts, view, "rxr", np.random.default_rng(3))
    b = render(facts, view, "rxr", np.random.default_rng(3))
    assert a == b


def test_side_and_identification_rules(samples):
    assert side_of(math.radians(90)) == "left" and side_of(math.radians(-90)) == "right"
    assert side_of(0.1) == "ahead" and side_of(math.pi) == "behind"
    view, _ = samples["r2r"][0]
    for o in view.spec.objects:
        same = [p for p in view.spec.objects if p.room == o.room and p.category == o.category]
        ident = identification(view.spec, o)
        if len(same) == 1:
            assert ident == "category"
        elif sum(p.colour == o.colour for p in same) == 1:
            assert ident == "colour"
        else:
            assert ident is None


def test_door_ranks_beyond_the_ordinals_render(samples):
    """A door with more passed doors before it than there are ordinal words still renders."""
    from tampnav_bench.episodes.instructions import DoorRef, PathFacts, Visit

    view, _ = samples["rxr"][0]
    hall, room = view.room_names[:2]
    passed = [(100 + i, 2 * i, "left") for i in range(7)]
    for rank in (1, 2, 3, 5, 6, 8):
        visits = [
            Visit([hall], "hallway", 0, 20, exit=DoorRef(1, 21, "left", rank), passed=passed),
            Visit([room], view.room_types[view.room_index[room]], 21, 30),
        ]
        facts = PathFacts(visits, 0.0, None, None, 31)
        for seed in range(20):
            text, mentions = render(facts, view, "rxr", np.random.default_rng(seed))
            assert "sixth" not in text and mentions["doors"].count(1) <= 1
            if 1 < rank <= 5:
                word = ("second", "third", "fourth", "fifth")[rank - 2]
                assert re.search(rf"{word} (door|doorway) on (your|the) left", text), text
