"""`align train` (pointer policy, Two-Level GRPO on CPU): runs, resumes, evaluates, reports."""

import csv
import json
import sys
from pathlib import Path

import pytest

torch = pytest.importorskip("torch")

sys.path.insert(0, str(Path(__file__).parent))
from test_align_rollout import _episode, write_bench  # noqa: E402

from tampnav_bench.align.train import TrainConfig, evaluate, train  # noqa: E402
from tampnav_bench.errors import TampNavError  # noqa: E402


@pytest.fixture(scope="module")
def bench(tmp_path_factory):
    root = tmp_path_factory.mktemp("b") / "bench"
    return write_bench(root, {"train": [_episode(i, seed=i) for i in range(3)],
                              "val_unseen": [_episode(10 + i, seed=20 + i) for i in range(2)]})


def _cfg(bench, **kw):
    base = dict(benchmark=str(bench), house_size="tiny", max_geodesic=50.0, groups=2,
                candidates=2, max_steps=2, iterations=2)
    base.update(kw)
    return TrainConfig(**base)


def _rows(out):
    with (out / "train.csv").open() as f:
        return list(csv.DictReader(f))


@pytest.mark.slow
def test_train_resume_evaluate_and_report(bench, tmp_path):
    out = tmp_path / "full"
    train(_cfg(bench), out, progress=False)
    first = _rows(out)
    assert [r["iteration"] for r in first] == ["0", "1"]
    assert (out / "checkpoint.pt").is_file() and (out / "reward_config.json").is_file()
    train(_cfg(bench, iterations=3), tmp_path / "other", progress=False)
    with pytest.raises(TampNavError, match="another config"):
        train(_cfg(bench, iterations=3, lr=0.5), out, progress=False)
    # Resume: same first rows, one more iteration.
    cfg3 = _cfg(bench, iterations=3)
    train(cfg3, out, progress=False)
    rows = _rows(out)
    assert len(rows) == 3
    strip = [{k: v for k, v in r.items() if k != "wall_s"} for r in rows]
    other = [{k: v for k, v in r.items() if k != "wall_s"} for r in _rows(tmp_path / "other")]
    assert strip == other, "an interrupted-and-resumed run equals an uninterrupted one"
    for r in rows:
        assert 0.0 <= float(r["success_reward"]) <= 1.0
    ev = evaluate(out / "checkpoint.pt", cfg3)
    assert set(ev) == {"10", "11"} and all(v in (0.0, 1.0) for v in ev.values())
    # Report over two variants.
    traj = tmp_path / "traj"
    train(_cfg(bench, variant="trajectory-only"), traj, progress=False)
    from tampnav_bench.align.report import write_report

    paths = write_report([out, traj], tmp_path / "rep")
    assert [p.name for p in paths] == ["learning_dynamics.png", "learning_dynamics.csv",
                                       "eval_val_unseen.csv", "summary.json"]
    s = json.loads((tmp_path / "rep" / "summary.json").read_text())
    assert {r["variant"] for r in s["evaluation"]} == {"full", "trajectory-only"}
    assert s["smoothed_at_last_common_iteration"]["full"]["iteration"] == 2


def test_variants_map_to_rollout_settings(bench):
    assert _cfg(bench).rollout(3).guided and _cfg(bench).rollout(3).candidates == 2
    ng = _cfg(bench, variant="no-guidance").rollout(0)
    assert not ng.guided and ng.candidates == 2
    assert _cfg(bench, variant="trajectory-only").rollout(0).candidates == 1
    with pytest.raises(TampNavError, match="did you mean 'full'"):
        _cfg(bench, variant="ful")
