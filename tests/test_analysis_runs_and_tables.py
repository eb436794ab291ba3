import json

import numpy as np
import pytest

from tampnav_bench.analysis import intervention, long_horizon
from tampnav_bench.analysis.runs import (
    RunLoadError,
    auto_labels,
    common_ids,
    groups_differing_only_in,
    load_run,
    load_runs,
)
from tampnav_bench.analysis.synthetic import make_record, write_run
from tampnav_bench.analysis.tables import main_table_markdown
from tampnav_bench.harness.config import RunConfig


def test_load_run_tolerates_a_cut_off_line_and_reports_bad_folders(tmp_path):
    d = write_run(tmp_path / "r", [make_record("1"), make_record("2", success=False)])
    with open(d / "episodes.jsonl", "a") as f:
        f.write('{"episode_id": "3", "metr')
    run = load_run(d)
    assert run.episode_ids == ["1", "2"] and run.style == "r2r"
    assert run.metric("success").tolist() == [1.0, 0.0]
    assert run.aggregate()["success_mean"] == pytest.approx(0.5)
    with pytest.raises(RunLoadError, match="config.json"):
        load_run(tmp_path)
    with pytest.raises(RunLoadError, match="not a run folder"):
        load_run(tmp_path / "nope")


def test_failed_episodes_count_as_failures(tmp_path):
    rec = make_record("1", error="policy raised ValueError")
    del rec["metrics"]["success"]
    run = load_run(write_run(tmp_path / "r", [rec, make_record("2")]))
    assert run.metric("success").tolist() == [0.0, 1.0]


def test_labels_ignore_how_runs_executed_and_fields_older_configs_lack(tmp_path):
    a = write_run(tmp_path / "a", [make_record("1")],
                  RunConfig(policy="oracle", executor="inline", policy_isolation="thread"))
    b = write_run(tmp_path / "b", [make_record("1")], RunConfig(policy="random", shard="0/2"))
    cfg = json.loads((a / "config.json").read_text())
    for key in ("languages", "roles", "executor", "policy_isolation"):  # an older run's config
        cfg["config"].pop(key)
    (a / "config.json").write_text(json.dumps(cfg))
    assert auto_labels(load_runs([a, b])) == ["oracle", "random"]
    c = write_run(tmp_path / "c", [make_record("1")], RunConfig(policy="oracle", seed=3))
    assert auto_labels(load_runs([a, c])) == ["oracle seed=0", "oracle seed=3"]


def test_labels_and_groups(tmp_path):
    a = write_run(tmp_path / "a", [make_record("1")], RunConfig(policy="oracle"))
    b = write_run(tmp_path / "b", [make_record("1")], RunConfig(policy="random"))
    c = write_run(tmp_path / "c", [make_record("1")],
                  RunConfig(policy="tampnav", policy_kwargs={"reasoning": "auto"}))
    d = write_run(tmp_path / "d", [make_record("1")],
                  RunConfig(policy="tampnav", policy_kwargs={"reasoning": "dense"}))
    e = write_run(tmp_path / "e", [make_record("1")],
                  RunConfig(policy="tampnav", policy_kwargs={"reasoning": "auto"},
                            depth_noise_sigma=0.1))
    runs = load_runs([a, b, c, d, e])
    assert auto_labels(runs[:2]) == ["oracle", "random"]
    assert [r.label for r in runs][2:] == ["tampnav reasoning=auto",
                                           "tampnav reasoning=dense",
                                           "tampnav σ=0.1 reasoning=auto"]
    assert auto_labels(runs[2:4]) == ["tampnav reasoning=auto", "tampnav reasoning=dense"]
    s = write_run(tmp_path / "s", [make_record("1")], RunConfig(policy="oracle", sample=100))
    assert auto_labels(load_runs([a, s, b])) == ["oracle full", "oracle sample=100",
                                                 "random full"]
    groups = groups_differing_only_in(runs, "policy_kwargs.reasoning")
    assert [[r.path.name for r in g] for g in groups] == [["c", "d"]]
    groups = groups_differing_only_in(runs, "depth_noise_sigma")
    assert [[r.path.name for r in g] for g in groups] == [["c", "e"]]
    x = write_run(tmp_path / "x" / "a", [make_record("1")], RunConfig(policy="oracle"))
    y = write_run(tmp_path / "y" / "a", [make_record("1")], RunConfig(policy="oracle"))
    assert [r.label for r in load_runs([x, y])] == ["x/a", "y/a"]
    labels = [r.label for r in load_runs([a, b, x])]
    assert labels[1:] == ["random", "oracle [x/a]"]
    assert labels[0] == f"oracle [{tmp_path.name}/a]"  # "a" alone is not unique
    from tampnav_bench.analysis.runs import duplicates

    assert duplicates(load_runs([a, b, x, y])) == {2: 0, 3: 0}


def test_main_table_puts_r2r_and_rxr_side_by_side(tmp_path):
    r2r = write_run(tmp_path / "r2r", [make_record("1", ne=1.0), make_record("2", ne=3.0,
                                                                             success=False)],
                    RunConfig(policy="oracle"))
    rxr = write_run(tmp_path / "rxr", [make_record("a", ndtw=0.9)],
                    RunConfig(policy="oracle", benchmark="rxr-proc-v1"), style="rxr")
    md = main_table_markdown(load_runs([r2r, rxr]))
    head = md.splitlines()[2]
    assert head == ("| Method | R2R NE↓ | R2R OS↑ | R2R SR↑ | R2R SPL↑ | RXR NE↓ | RXR SR↑ | "
                    "RXR SPL↑ | RXR nDTW↑ |")
    row = md.splitlines()[4]
    assert row.startswith("| oracle | 2.00 | 50.0 | 50.0 |") and row.endswith("| 90.0 |")


def test_long_horizon_bins():
    assert long_horizon.bin_index(12.5) is None
    assert long_horizon.bin_index(12.51) == 0          # 50.04 actions
    assert long_horizon.bin_index(15.0) == 1           # 60 actions
    assert long_horizon.bin_index(52.4) == 15          # 209.6 actions: 200–210
    assert long_horizon.bin_index(60.0) == 16          # 240 actions: 210+
    labels = long_horizon.bin_labels()
    assert labels[0] == "50–60" and labels[-1] == "210+" and len(labels) == 17


def test_long_horizon_table(tmp_path):
    def recs(fail):
        out = []
        for i, L in enumerate([5.0, 13.0, 14.0, 20.0, 60.0]):
            out.append(make_record(str(i), path=((0, 0), (L, 0)), success=i not in fail))
        return out
    a = write_run(tmp_path / "a", recs(set()), RunConfig(policy="oracle"))
    b = write_run(tmp_path / "b", recs({1, 4}), RunConfig(policy="random"))
    t = long_horizon.long_horizon_table(load_runs([a, b]), n_resamples=200)
    assert t["mode"] == "shared"
    assert [x["n"] for x in t["totals"]] == [4, 4]
    assert [x["SR"] for x in t["totals"]] == [100.0, 50.0]
    bins = {b["bin"]: b for b in t["bins"]}
    assert bins["50–60"]["count"] == 2 and bins["210+"]["count"] == 1
    assert bins["50–60"]["sr"]["random"] == 50.0 and bins["210+"]["sr"]["random"] == 0.0
    md = long_horizon.format_markdown(t)
    assert "| 210+ | 1 | 100.0 | 0.0 |" in md
    # A run on a subset of the episodes is left out (and said so), not allowed to shrink
    # the others' comparison to its own episodes.
    sub = write_run(tmp_path / "s", recs(set())[:3], RunConfig(policy="blind"))
    t = long_horizon.long_horizon_table(load_runs([a, b, sub]), n_resamples=200)
    assert [x["n"] for x in t["totals"]] == [4, 4]
    assert [(x["run"], x["covers"], x["of"]) for x in t["excluded"]] == [("blind", 3, 5)]
    assert "Left out (each runs on a subset of the episodes compared here): blind (3 of the 5 " \
        "episodes of r2r-proc-v1 / val_unseen)." in long_horizon.format_markdown(t)


def test_intervention_table(tmp_path):
    paths = []
    for strat, every, fails in (("dense", 1, set()), ("fixed", 3, {0, 1}), ("auto", 4, {0}),
                                ("never", 0, {0, 1, 2})):
        recs = []
        for i in range(6):
            flags = [every > 0 and k % every == 0 for k in range(4)]
            recs.append(make_record(str(i), reasoned=flags, success=i not in fails))
        paths.append(write_run(tmp_path / strat, recs,
                               RunConfig(policy="tampnav", policy_kwargs={"reasoning": strat})))
    runs = load_runs(paths[::-1])  # order does not matter
    t = intervention.intervention_table(runs, n_resamples=500)
    rows = {r["strategy"]: r for r in t["rows"]}
    assert [r["strategy"] for r in t["rows"]] == ["dense", "fixed", "auto", "never"]
    assert rows["dense"]["cot_ratio"] == 100.0 and rows["never"]["cot_ratio"] == 0.0
    assert rows["fixed"]["cot_ratio"] == 50.0 and rows["auto"]["cot_ratio"] == 25.0
    assert rows["auto"]["call_reduction"] == pytest.approx(75.0)
    assert rows["fixed"]["dSR"] == pytest.approx(-100 * 2 / 6)
    md = intervention.format_markdown(t)
    assert "| auto | 25.0 | 83.3 |" in md and "−75.0%" in md
    # Without a dense run, Δ is against auto and there is no call reduction.
    t = intervention.intervention_table([r for r in runs if intervention.strategy(r) in
                                         ("auto", "never")], n_resamples=200)
    never = {r["strategy"]: r for r in t["rows"]}["never"]
    assert t["reference"] == "auto" and never["dSR"] == pytest.approx(-100 * 2 / 6)
    assert "call_reduction" not in never
    assert "Δ against auto" in intervention.format_markdown(t)
    # A run made without --reasoning is known by the policy's resolved default.
    default = write_run(tmp_path / "default", [make_record("1")], RunConfig(policy="tampnav"))
    cfg = json.loads((default / "config.json").read_text())
    cfg["policy"]["config"] = {"reasoning": "auto"}
    (default / "config.json").write_text(json.dumps(cfg))
    assert intervention.strategy(load_runs([default])[0]) == "auto"


def test_common_ids(tmp_path):
    a = write_run(tmp_path / "a", [make_record(i) for i in "123"])
    b = write_run(tmp_path / "b", [make_record(i) for i in "32"], RunConfig(seed=1))
    assert common_ids(load_runs([a, b])) == ["2", "3"]
    assert json.loads((a / "config.json").read_text())["benchmark"]["style"] == "r2r"
    assert np.isfinite(load_run(a).metric("ne")).all()


def test_main_table_uses_the_labels_the_user_gave(tmp_path):
    a = write_run(tmp_path / "a", [make_record("1")], RunConfig(policy="oracle"))
    b = write_run(tmp_path / "b", [make_record("1")], RunConfig(policy="random"))
    md = main_table_markdown(load_runs([a, b], labels=["v2 oracle", "v2 random"]))
    assert "| v2 oracle |" in md and "| v2 random |" in md
    md = main_table_markdown(load_runs([a, b]))
    assert "| oracle |" in md and "v2 oracle" not in md
