"""Episode generation (determinism, expert actions) and the committed procedural benchmarks."""

import gzip
import hashlib
import json
import math

import numpy as np
import pytest

from tampnav_bench.episodes.benchmarks import SPLITS, episodes_root, get_benchmark
from tampnav_bench.episodes.generate import (
    BENCHMARKS,
    EPISODE_GENERATOR,
    BenchmarkPlan,
    SplitPlan,
    build_benchmark,
    expert_actions,
    self_overlap,
    simplify,
)
from tampnav_bench.episodes.instructions import INSTRUCTION_GENERATOR, HouseView, verify_mentions
from tampnav_bench.episodes.stats import (
    LONG_BIN_LABELS,
    long_bin,
    long_horizon_bins,
    reference_length,
    split_stats,
)
from tampnav_bench.scenes.procgen import GENERATOR_VERSION
from tampnav_bench.scenes.scene import get_scene

IDS = ("r2r-proc-v1", "rxr-proc-v1")
SIZES = {
    "r2r-proc-v1": {"train": 10819, "val_seen": 778, "val_unseen": 1839, "test": 3408},
    "rxr-proc-v1": {"train": 6000, "val_seen": 700, "val_unseen": 1500, "test": 2000},
}
#: The small val_unseen house whose episodes are re-checked against the scene.
CHECK_HOUSE = "house-gen-v1-small-s2005"


# --------------------------------------------------------------------------- generation


def test_build_is_deterministic(tmp_path):
    plan = BenchmarkPlan("det-r2r", "r2r", (SplitPlan("val_unseen", 6, ((9100, "small"),)),))
    a = build_benchmark(plan, tmp_path / "a", processes=1)
    b = build_benchmark(plan, tmp_path / "b", processes=1)
    for name in ("val_unseen.json.gz", "val_unseen_gt.json.gz", "benchmark.json"):
        assert (a / name).read_bytes() == (b / name).read_bytes(), name
    bench = get_benchmark(str(a))
    assert len(bench.episodes("val_unseen")) == 6


def test_expert_actions_follow_locations():
    locs = np.array([[0, 0], [0.25, 0], [0.5, 0], [0.5, 0.25], [0.5, 0.5]])
    acts = expert_actions(locs, start_yaw=math.pi / 2)
    assert acts == [3] * 6 + [1, 1] + [2] * 6 + [1, 1, 0]
    assert acts.count(1) == len(locs) - 1


def test_path_helpers():
    line = np.array([[0, 0, 0], [1, 0.001, 0], [2, 0, 0], [2, 1, 0]], dtype=float)
    assert simplify(line).tolist() == [[0, 0, 0], [2, 0, 0], [2, 1, 0]]
    out_back = np.array([[x, 0] for x in np.arange(0, 3, 0.25)] +
                        [[x, 0.05] for x in np.arange(3, 0, -0.25)])
    assert self_overlap(out_back) > 1.0
    assert self_overlap(np.array([[x, 0] for x in np.arange(0, 5, 0.25)])) == 0.0


def test_long_horizon_bins():
    assert long_bin(12.5) is None and long_bin(12.51) == 0
    assert long_bin(15.0) == 1 and long_bin(52.4) == 15 and long_bin(52.5) == 16
    assert long_bin(80.0) == 16 and LONG_BIN_LABELS[0] == "50-59" and LONG_BIN_LABELS[-1] == "210+"
    assert sum(long_horizon_bins([1.0, 13.0, 60.0]).values()) == 2


def test_plans_split_houses_and_sizes():
    for bid in IDS:  # the v2 plans are checked in test_benchmark_v2.py
        plan = BENCHMARKS[bid]
        train = {s for s, _ in plan.split("train").houses}
        assert {s for s, _ in plan.split("val_seen").houses} <= train
        for unseen in ("val_unseen", "test"):
            assert not train & {s for s, _ in plan.split(unseen).houses}
        for sp in plan.splits:
            assert sum(sp.allocation()) == sp.n_episodes == SIZES[bid][sp.name]
        sizes = [size for sp in plan.splits for _, size in sp.houses]
        assert sizes.count("large") + sizes.count("medium") >= 0.85 * len(sizes)
    r2r = BENCHMARKS["r2r-proc-v1"]
    assert [len(r2r.split(s).houses) for s in SPLITS] == [61, 53, 11, 18]


# --------------------------------------------------------------------------- committed data


@pytest.fixture(scope="module", params=IDS)
def bench(request):
    return get_benchmark(request.param)


def _raw(bench, split):
    """The split's episode records as plain JSON (fast; loading is tested on val_unseen)."""
    path = bench.path / bench.manifest["splits"][split]["file"]
    return json.loads(gzip.decompress(path.read_bytes()))["episodes"]


def test_manifest_and_hashes(bench):
    m = bench.manifest
    assert m["benchmark_id"] == bench.path.name
    assert m["style"] == bench.benchmark_id[:3]
    assert m["generators"] == {"house": GENERATOR_VERSION, "episode": EPISODE_GENERATOR,
                               "instruction": INSTRUCTION_GENERATOR}
    assert m["regenerate"] == f"tampnav-bench episodes build --benchmark {bench.benchmark_id}"
    assert bench.splits == SPLITS
    for split, entry in m["splits"].items():
        for key in ("file", "gt_file"):
            digest = hashlib.sha256((bench.path / entry[key]).read_bytes()).hexdigest()
            assert digest == entry[f"{key}_sha256"], (split, key)
        assert entry["n_episodes"] == SIZES[bench.benchmark_id][split]
    assert bench.path.parent == episodes_root()


def test_unseen_houses_disjoint_from_train(bench):
    train = set(bench.houses("train"))
    assert set(bench.houses("val_seen")) <= train and len(bench.houses("val_seen")) == 53
    for split in ("val_unseen", "test"):
        assert not train & set(bench.houses(split))
        assert {e["scene_id"] for e in _raw(bench, split)} == set(bench.houses(split))
    assert {e["scene_id"] for e in _raw(bench, "train")} == train
    assert len(bench.houses("train")) == 61 and len(bench.houses("val_unseen")) == 11


@pytest.fixture(scope="module")
def val_unseen(bench):
    return bench.episodes("val_unseen"), bench.ground_truth("val_unseen")


def test_episodes_paths_and_ground_truth(bench, val_unseen):
    episodes, gt = val_unseen
    assert len(episodes) == SIZES[bench.benchmark_id]["val_unseen"] == len(gt)
    for ep in episodes:
        ref = ep.reference_path_mj
        assert np.allclose(ref[0], ep.start_xyz_mj) and np.allclose(ref[-1], ep.goal_xyz_mj)
        g = gt[ep.episode_id]
        locs = g.locations_mj
        assert np.allclose(locs[0], ep.start_xyz_mj) and np.allclose(locs[-1], ep.goal_xyz_mj)
        step = np.linalg.norm(np.diff(locs, axis=0), axis=1)
        assert step.max() <= 0.25 + 1e-3
        assert g.forward_steps == len(locs) - 1 == g.actions.count(1)
        assert g.actions[-1] == 0 and set(g.actions) <= {0, 1, 2, 3}
        d = ep.info["geodesic_distance"]
        if bench.style == "r2r":
            assert ep.id_is_int and len(ep.instruction.instruction_tokens) == 200
            assert abs(reference_length(ep) - d) < 1e-2
        else:
            assert ep.info["role"] == "guide" and ep.instruction.language == "en-US"
            assert ep.info["path_length"] >= d - 1e-2
            assert abs(reference_length(ep) - ep.info["path_length"]) < 1e-2
        assert "mentions" in ep.info


def test_path_length_distribution(bench, val_unseen):
    s = split_stats(val_unseen[0])
    if bench.style == "r2r":
        assert 9.0 <= s["geodesic_m"]["mean"] <= 11.5
        assert s["geodesic_m"]["p10"] >= 5.0 and s["geodesic_m"]["p90"] <= 20.0
        assert 25 <= s["words"]["mean"] <= 35 and s["sentences"]["max"] <= 4
    else:
        assert s["reference_m"]["mean"] > s["geodesic_m"]["mean"] + 0.5
        assert s["words"]["mean"] >= 70
        shortest = sum(abs(reference_length(e) - e.info["geodesic_distance"]) < 1e-2
                       for e in val_unseen[0])
        assert 0.1 * len(val_unseen[0]) < shortest < 0.6 * len(val_unseen[0])


def test_long_horizon_bins_populated_on_val_unseen(val_unseen):
    bins = long_horizon_bins(reference_length(e) for e in val_unseen[0])
    assert all(n > 0 for n in bins.values()), bins


def test_val_seen_episodes_disjoint_from_train(bench):
    def pairs(split):
        return {(e["scene_id"], *e["start_position"], *e["goals"][0]["position"])
                for e in _raw(bench, split)}

    assert not pairs("train") & pairs("val_seen")


def test_reachable_rooms_and_mentions_on_a_house(bench, val_unseen):
    episodes, gt = val_unseen
    scene = get_scene(CHECK_HOUSE)
    nm, view = scene.navmap(), HouseView.from_scene(scene)
    mine = [e for e in episodes if e.scene_id == CHECK_HOUSE]
    assert len(mine) >= 20
    for ep in mine:
        start, goal = ep.start_xyz_mj[:2], ep.goal_xyz_mj[:2]
        assert nm.component(start) == nm.component(goal) != 0
        locs = gt[ep.episode_id].locations_mj
        text = ep.instruction.instruction_text
        assert verify_mentions(view, locs, ep.start_yaw_mj, text, ep.info["mentions"]) == []
        if bench.style == "r2r":
            a, b = view.rooms_at(np.array([start, goal]))
            assert a >= 0 and b >= 0 and a != b


def test_cli_stats_json(capsys):
    from tampnav_bench.cli.main import main

    assert main(["episodes", "stats", "--benchmark", "r2r-proc-v1", "--split", "val_unseen",
                 "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    s = out["r2r-proc-v1"]["val_unseen"]
    assert s["episodes"] == 1839 and s["houses"] == 11
    assert list(s["long_horizon"]["bins"]) == list(LONG_BIN_LABELS)
