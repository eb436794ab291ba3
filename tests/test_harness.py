import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from tampnav_bench.harness.config import RunConfig
from tampnav_bench.harness.results import RunDir, strip_timing
from tampnav_bench.harness.run import run

TESTS = Path(__file__).parent
sys.path.insert(0, str(Path(__file__).parent))
from _tinybench import make_bench  # noqa: E402


@pytest.fixture(autouse=True)
def _importable_test_policies(monkeypatch):
    monkeypatch.syspath_prepend(str(TESTS))
    path = os.pathsep.join([str(TESTS), os.environ.get("PYTHONPATH", "")])
    monkeypatch.setenv("PYTHONPATH", path)


@pytest.fixture(scope="module")
def bench_dir(tmp_path_factory):
    """A small benchmark folder on the committed tiny scenes (8 episodes)."""
    return make_bench(tmp_path_factory.mktemp("bench") / "tiny-test-v1")


def _cfg(bench_dir, **kw):
    base = {"policy": "_policies:FloorWalker", "benchmark": str(bench_dir), "split": "val_unseen",
            "seed": 7}
    base.update(kw)
    return RunConfig(**base)


def _records(out):
    return {k: strip_timing(v) for k, v in RunDir(out).finished().items()}


def test_run_writes_config_records_and_summary(bench_dir, tmp_path):
    summary = run(_cfg(bench_dir), tmp_path / "r", progress=False)
    out = tmp_path / "r"
    cfg = json.loads((out / "config.json").read_text())
    assert cfg["config"]["policy"] == "_policies:FloorWalker"
    assert cfg["versions"]["mujoco"] and cfg["benchmark"]["id"] == "tiny-test-v1"
    recs = _records(out)
    assert len(recs) == 8
    rec = next(iter(recs.values()))
    for key in ("metrics", "d0", "goal", "trajectory", "reference", "decisions", "stop_called",
                "end_reason", "split"):
        assert key in rec
    traj = np.array(rec["trajectory"])
    assert np.all(np.linalg.norm(np.diff(traj, axis=0), axis=1) <= 0.25 + 1e-6)
    # nDTW = exp(-DTW(P, R) / (|R| · 3)) with R the recorded reference = the stored _gt
    # locations (mapped to MuJoCo), never resampled again.
    from tampnav_bench.metrics.dtw import dtw
    from tampnav_bench.metrics.geometry import drop_consecutive_duplicates

    for r in recs.values():
        ref, p = np.array(r["reference"]), drop_consecutive_duplicates(np.array(r["trajectory"]))
        assert r["metrics"]["ndtw"] == pytest.approx(
            math.exp(-dtw(p, ref) / (len(ref) * 3.0)), abs=2e-4)  # records round to 0.1 mm
    d = rec["decisions"][0]
    assert {"view", "pixel", "target", "reasoned", "reasoning", "collisions", "pose"} <= set(d)
    assert summary["metrics"]["n_episodes"] == 8 and summary["metrics"]["n_failed"] == 0
    assert json.loads((out / "summary.json").read_text())["metrics"]["n_episodes"] == 8


def test_same_seed_same_records_whatever_the_workers(bench_dir, tmp_path):
    run(_cfg(bench_dir, workers=1), tmp_path / "a", progress=False)
    run(_cfg(bench_dir, workers=2), tmp_path / "b", progress=False)
    a, b = _records(tmp_path / "a"), _records(tmp_path / "b")
    assert a.keys() == b.keys()
    for k in a:
        assert a[k] == b[k], k
    run(_cfg(bench_dir, seed=8), tmp_path / "c", progress=False)
    c = _records(tmp_path / "c")
    assert any(a[k]["decisions"] != c[k]["decisions"] for k in a)


def test_policy_failures_are_recorded_and_the_run_goes_on(bench_dir, tmp_path):
    for name, reason in (("Crashes", "policy_error"), ("Hangs", "policy_timeout")):
        cfg = _cfg(bench_dir, policy=f"_policies:{name}", limit=2, step_timeout=0.5)
        summary = run(cfg, tmp_path / name, progress=False)
        recs = _records(tmp_path / name)
        assert len(recs) == 2
        for r in recs.values():
            assert r["end_reason"] == reason and r["error"]
            assert r["metrics"]["success"] == 0.0
        assert summary["metrics"]["n_failed"] == 2
    summary = run(_cfg(bench_dir, policy="_policies:Garbage", limit=2), tmp_path / "g",
                  progress=False)
    for r in _records(tmp_path / "g").values():
        assert r["error"] is None and r["stop_called"]
        assert "PolicyOutput" in r["decisions"][0]["invalid"]
        assert "outside" in r["decisions"][1]["invalid"]


def test_resume_after_sigkill(bench_dir, tmp_path):
    out = tmp_path / "killed"
    cmd = [sys.executable, "-m", "tampnav_bench.cli.main", "run", "--policy",
           "_policies:FloorWalker", "--policy-arg", "sleep=0.3", "--benchmark", str(bench_dir),
           "--split", "val_unseen", "--seed", "7", "--out", str(out), "--no-progress"]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                            env={**os.environ, "MUJOCO_GL": "egl"})
    deadline = time.time() + 120
    jsonl = out / "episodes.jsonl"
    while time.time() < deadline:
        if jsonl.exists() and jsonl.read_text().count("\n") >= 2:
            break
        if proc.poll() is not None:
            pytest.fail(f"run ended early: {proc.stderr.read().decode()[-2000:]}")
        time.sleep(0.05)
    children = _descendants(proc.pid)
    assert children  # the pool worker(s) and their policy processes
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    _assert_all_exit(children)  # no orphan outlives a SIGKILLed driver
    partial = _records(out)
    assert 2 <= len(partial) < 8
    # Simulate a kill in the middle of writing a record.
    with open(jsonl, "a") as f:
        f.write('{"episode_id": "7", "trunc')
    done = subprocess.run(cmd, capture_output=True, env={**os.environ, "MUJOCO_GL": "egl"})
    assert done.returncode == 0, done.stderr.decode()[-2000:]
    lines = [json.loads(x) for x in jsonl.read_text().splitlines()]
    ids = [r["episode_id"] for r in lines]
    assert sorted(ids) == sorted(set(ids)) and len(ids) == 8
    run(_cfg(bench_dir, policy_kwargs={"sleep": 0.3}), tmp_path / "clean", progress=False)
    assert _records(out) == _records(tmp_path / "clean")


def _descendants(pid):
    import psutil

    return psutil.Process(pid).children(recursive=True)


def _assert_all_exit(procs, timeout=30):
    import psutil

    gone, alive = psutil.wait_procs(procs, timeout=timeout)
    assert not alive, f"orphaned processes: {[p.pid for p in alive]}"


def test_resume_refuses_a_different_config(bench_dir, tmp_path):
    from tampnav_bench.harness.results import RunDirError

    run(_cfg(bench_dir, limit=1), tmp_path / "r", progress=False)
    with pytest.raises(RunDirError, match="seed"):
        run(_cfg(bench_dir, limit=1, seed=99), tmp_path / "r", progress=False)


def test_resume_refuses_results_of_another_episode_file(bench_dir, tmp_path):
    from tampnav_bench.harness.results import RunDirError

    out = tmp_path / "r"
    run(_cfg(bench_dir, limit=1), out, progress=False)
    cfg = json.loads((out / "config.json").read_text())
    cfg["benchmark"]["split_sha256"] = "0" * 64  # as if the split file had changed since
    (out / "config.json").write_text(json.dumps(cfg))
    with pytest.raises(RunDirError, match="another version of the episode file"):
        run(_cfg(bench_dir, limit=1), out, progress=False)
