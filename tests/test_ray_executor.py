"""``--executor ray`` on a real local Ray cluster (127.0.0.1, 2 CPUs) with a worker killed."""

import json
import os
import signal
import sys
import threading
import time
from pathlib import Path

import pytest

ray = pytest.importorskip("ray")
psutil = pytest.importorskip("psutil")

from tampnav_bench.harness.config import RunConfig  # noqa: E402
from tampnav_bench.harness.results import strip_timing  # noqa: E402
from tampnav_bench.harness.run import run  # noqa: E402

TESTS = Path(__file__).parent
sys.path.insert(0, str(TESTS))
from _tinybench import make_bench  # noqa: E402


@pytest.fixture(autouse=True)
def _importable_test_policies(monkeypatch):
    monkeypatch.syspath_prepend(str(TESTS))
    monkeypatch.setenv("PYTHONPATH", os.pathsep.join([str(TESTS),
                                                      os.environ.get("PYTHONPATH", "")]))


def ray_task_workers() -> list[psutil.Process]:
    """Workers of the Ray instance this test started (descendants) running an episode task."""
    me = os.getpid()
    out = []
    for p in psutil.process_iter(["cmdline"]):
        cmd = p.info.get("cmdline") or []
        try:
            if cmd and cmd[0].startswith("ray::_task_body") and \
                    me in {a.pid for a in p.parents()}:
                out.append(p)
        except psutil.Error:
            pass
    return out


def kill_one_worker_after(jsonl: Path, n_records: int, killed: list) -> threading.Thread:
    """A thread that SIGKILLs one busy Ray worker once ``n_records`` lines are written."""
    def body():
        deadline = time.time() + 300
        while time.time() < deadline:
            done = jsonl.exists() and jsonl.read_text().count("\n") >= n_records
            busy = ray_task_workers() if done else []
            if busy:
                os.kill(busy[0].pid, signal.SIGKILL)
                killed.append(busy[0].pid)
                return
            time.sleep(0.05)

    t = threading.Thread(target=body, daemon=True)
    t.start()
    return t


def _lines(out):
    return [json.loads(x) for x in (Path(out) / "episodes.jsonl").read_text().splitlines()]


def test_ray_quick_run_matches_local(tmp_path):
    bench = make_bench(tmp_path / "ray-quick-v1", n=3)
    cfg = {"policy": "_policies:FloorWalker", "benchmark": str(bench), "split": "val_unseen",
           "seed": 7, "workers": 2}
    run(RunConfig(**cfg, executor="ray"), tmp_path / "ray", progress=False)
    run(RunConfig(**cfg, executor="inline"), tmp_path / "inline", progress=False)
    a = {r["episode_id"]: strip_timing(r) for r in _lines(tmp_path / "ray")}
    b = {r["episode_id"]: strip_timing(r) for r in _lines(tmp_path / "inline")}
    assert a == b and len(a) == 3
    assert json.loads((tmp_path / "ray" / "config.json").read_text())["config"]["executor"] \
        == "ray"


@pytest.mark.slow
def test_ray_run_survives_a_killed_worker_and_matches_local(tmp_path):
    bench = make_bench(tmp_path / "ray-tiny-v1", n=6)
    cfg = {"policy": "_policies:FloorWalker", "policy_kwargs": {"sleep": 0.4},
           "benchmark": str(bench), "split": "val_unseen", "seed": 7, "workers": 2}
    killed: list[int] = []
    t = kill_one_worker_after(tmp_path / "ray" / "episodes.jsonl", 1, killed)
    summary = run(RunConfig(**cfg, executor="ray"), tmp_path / "ray", progress=False)
    t.join(1)
    assert killed, "no busy Ray worker was found to kill"
    recs = _lines(tmp_path / "ray")
    ids = [r["episode_id"] for r in recs]
    assert sorted(ids) == [str(i) for i in range(6)] and len(set(ids)) == 6
    assert all(r["error"] is None for r in recs)  # the killed task was retried by Ray
    run(RunConfig(**cfg), tmp_path / "local", progress=False)
    local = {r["episode_id"]: strip_timing(r) for r in _lines(tmp_path / "local")}
    assert {r["episode_id"]: strip_timing(r) for r in recs} == local
    assert summary["metrics"]["n_episodes"] == 6
    assert not ray.is_initialized()  # the private local instance was shut down


@pytest.mark.slow
def test_ray_records_an_episode_that_kills_every_worker(tmp_path):
    bench = make_bench(tmp_path / "ray-dies-v1", n=3)
    cfg = RunConfig(policy="_policies:Dies", policy_kwargs={"how": {"1": "sigkill"}},
                    benchmark=str(bench), split="val_unseen", seed=7, workers=2,
                    executor="ray", policy_isolation="thread")
    run(cfg, tmp_path / "r", progress=False)
    recs = {r["episode_id"]: r for r in _lines(tmp_path / "r")}
    assert len(recs) == 3 and recs["0"]["error"] is None and recs["2"]["error"] is None
    assert recs["1"]["end_reason"] == "worker_died"
    assert recs["1"]["error"].startswith("Ray worker died while running this episode "
                                         "(tried 2 times)")
