import numpy as np
import pytest

from tampnav_bench.analysis import reasoning
from tampnav_bench.analysis.runs import load_run, load_runs
from tampnav_bench.analysis.synthetic import make_record, write_run
from tampnav_bench.harness.config import RunConfig

DOOR = (2.5, 3.0)  # the tiny house's only door (kitchen ↔ living room)


def _run(tmp_path, name, reason_at_door: bool):
    recs = []
    for i in range(6):
        # Start in the kitchen, pass the door, end in the living room.
        path = ((0.6, 0.6 + 0.1 * i), DOOR, (5.2, 0.4))  # goal 3.75 m from the door
        flags = [False, True, False, False] if reason_at_door else [True, False, False, True]
        recs.append(make_record(str(i), path=path, reasoned=flags, n_decisions=4))
    # Put decision 1 exactly at the door: make_record spaces decisions along the path.
    for r in recs:
        r["decisions"][1]["pose"] = [DOOR[0], DOOR[1], 0.0]
    kw = {"reasoning": "auto" if reason_at_door else "fixed"}
    return write_run(tmp_path / name, recs, RunConfig(policy="tampnav", policy_kwargs=kw))


def test_decision_positions_use_the_pose_or_the_trajectory():
    rec = make_record("1", path=((0.0, 0.0), (3.0, 0.0)), n_decisions=4)
    with_pose = reasoning.decision_positions(rec)
    assert with_pose.shape == (4, 2)
    for d in rec["decisions"]:
        del d["pose"]
    rebuilt = reasoning.decision_positions(rec)
    assert np.allclose(rebuilt, with_pose, atol=1e-3)
    assert reasoning.decision_positions({"decisions": []}).shape == (0, 2)


def test_class_shares(tmp_path):
    run = load_run(_run(tmp_path, "auto", True))
    pts = reasoning.decision_points(run)
    assert len(pts) == 24 and sum(p.reasoned for p in pts) == 6
    s = reasoning.class_shares(pts)
    assert s["doorway"]["reasoning_share"] == 1.0
    assert s["doorway"]["cot_ratio"] == 1.0 and s["doorway"]["lift"] > 1
    assert sum(v["decision_share"] for v in s.values()) == pytest.approx(1.0)
    # The last decision of each episode is within 3 m of the goal.
    assert s["near_target"]["decisions"] >= 6


def test_kde_is_a_density_centred_on_the_points():
    g = np.linspace(-3, 3, 121)
    d = reasoning.kde_on_grid(np.array([[0.0, 0.0]]), g, g, bandwidth=0.5)
    assert d.shape == (121, 121)
    assert np.unravel_index(d.argmax(), d.shape) == (60, 60)
    assert d.sum() * (g[1] - g[0]) ** 2 == pytest.approx(1.0, rel=1e-3)
    pts = np.random.default_rng(0).normal(size=(50, 2))
    s = reasoning.kde_on_grid(pts, g, g, bandwidth="scott")
    assert s.sum() * (g[1] - g[0]) ** 2 == pytest.approx(1.0, rel=0.05)
    with pytest.raises(ValueError):
        reasoning.kde_on_grid(pts, g, g, bandwidth=0)


def test_heatmap_figures(tmp_path):
    runs = load_runs([_run(tmp_path, "fixed", False), _run(tmp_path, "auto", True)])
    assert [r.label for r in runs] == ["tampnav reasoning=fixed", "tampnav reasoning=auto"]
    assert reasoning.top_houses(runs) == ["house-gen-v1-tiny-s0000"]
    p = reasoning.plot_heatmaps(runs, tmp_path / "h.png", caption="tampnav-bench analyze ...")
    assert p.stat().st_size > 20_000
    p = reasoning.plot_aggregate(runs, tmp_path / "a.png")
    assert p.stat().st_size > 5_000
    pts, w, n_h = reasoning.normalised_points(runs[1])
    assert n_h == 1 and w.sum() == pytest.approx(1.0) and ((pts >= 0) & (pts <= 1)).all()
    shares = {r.label: reasoning.class_shares(reasoning.decision_points(r)) for r in runs}
    assert reasoning.plot_shares(shares, tmp_path / "s.png").stat().st_size > 5_000
    md = reasoning.shares_markdown(shares)
    assert "| tampnav reasoning=auto | doorway | 6 | 100.0 |" in md
