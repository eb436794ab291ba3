"""Ray run with a worker killed mid-run vs a local run: same records, same metrics.

Usage (about 10 min on 2 busy cores)::

    nice python benchmarks/ray_vs_local_200.py [--n 200] [--out /tmp/ray-vs-local]

Starts a real Ray head node on 127.0.0.1 with 2 CPUs (``ray start --head --block`` in its own
process group, stopped by that group's id at the end), runs ``oracle`` on ``--n`` sampled
r2r-proc-v1 val_unseen episodes through ``--executor ray --address 127.0.0.1:PORT`` while a
thread SIGKILLs one busy Ray worker after ``--kill-after`` records, then runs the same config
with the local executor, and compares: record count, duplicate ids, every record (timing
fields aside) and the summary metrics.
"""

from __future__ import annotations

import argparse
import json
import os
import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

from tampnav_bench.harness.config import RunConfig
from tampnav_bench.harness.results import strip_timing
from tampnav_bench.harness.run import run


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def start_head(port: int) -> subprocess.Popen:
    ray = Path(sys.executable).with_name("ray")
    proc = subprocess.Popen(
        [str(ray), "start", "--head", "--block", "--node-ip-address", "127.0.0.1",
         "--port", str(port), "--num-cpus", "2", "--include-dashboard", "false",
         "--disable-usage-stats"],
        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
    import ray as ray_mod

    deadline = time.time() + 120
    while time.time() < deadline:
        try:
            ray_mod.init(address=f"127.0.0.1:{port}", logging_level="ERROR",
                         log_to_driver=False)
            ray_mod.shutdown()
            return proc
        except Exception:  # noqa: BLE001 - not up yet
            time.sleep(1)
    raise SystemExit("ray head did not come up")


def busy_workers(head_pid: int) -> list[int]:
    """Ray workers of *our* head node (descendants of it) running an episode task."""
    import psutil

    out = []
    for p in psutil.process_iter(["cmdline"]):
        cmd = p.info.get("cmdline") or []
        if cmd and cmd[0].startswith("ray::_task_body"):
            try:
                if head_pid in {a.pid for a in p.parents()}:
                    out.append(p.pid)
            except psutil.Error:
                pass
    return out


def killer(jsonl: Path, after: int, head_pid: int, log: list) -> None:
    deadline = time.time() + 3600
    while time.time() < deadline:
        n = jsonl.read_text().count("\n") if jsonl.exists() else 0
        if n >= after:
            pids = busy_workers(head_pid)
            if pids:
                os.kill(pids[0], signal.SIGKILL)
                log.append((pids[0], n))
                return
        time.sleep(0.05)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--n", type=int, default=200)
    ap.add_argument("--kill-after", type=int, default=60)
    ap.add_argument("--out", type=Path, default=Path("/tmp/ray-vs-local"))
    a = ap.parse_args()
    signal.signal(signal.SIGTERM, lambda *_: sys.exit(1))  # so the head is stopped below
    base = {"policy": "oracle", "benchmark": "r2r-proc-v1", "split": "val_unseen",
            "sample": a.n, "seed": 0, "workers": 2}
    port = free_port()
    head = start_head(port)
    pgid = os.getpgid(head.pid)
    killed: list = []
    ray_out, local_out = a.out / "ray", a.out / "local"
    try:
        t = threading.Thread(target=killer, args=(ray_out / "episodes.jsonl", a.kill_after,
                                                  head.pid, killed), daemon=True)
        t.start()
        t0 = time.perf_counter()
        s_ray = run(RunConfig(**base, executor="ray", address=f"127.0.0.1:{port}"), ray_out,
                    progress=False)
        t_ray = time.perf_counter() - t0
    finally:
        os.killpg(pgid, signal.SIGTERM)
        head.wait(60)
    t0 = time.perf_counter()
    s_local = run(RunConfig(**base, executor="local"), local_out, progress=False)
    t_local = time.perf_counter() - t0

    def load(p):
        return [json.loads(x) for x in (p / "episodes.jsonl").read_text().splitlines()]

    ray_recs, local_recs = load(ray_out), load(local_out)
    ids = [r["episode_id"] for r in ray_recs]
    same = ({r["episode_id"]: strip_timing(r) for r in ray_recs}
            == {r["episode_id"]: strip_timing(r) for r in local_recs})
    print(f"killed Ray worker pid {killed[0][0]} after {killed[0][1]} records" if killed
          else "NO WORKER WAS KILLED")
    print(f"ray:   {len(ray_recs)} records, {len(set(ids))} unique ids, "
          f"{len(ids) - len(set(ids))} duplicates, {sum(bool(r['error']) for r in ray_recs)} "
          f"failed, max attempts recorded {max(r.get('attempts', 1) for r in ray_recs)}, "
          f"{t_ray:.0f} s")
    print(f"local: {len(local_recs)} records, {t_local:.0f} s")
    print(f"every record identical (timing fields aside): {same}")
    print(f"summary metrics identical: {s_ray['metrics'] == s_local['metrics']}")
    for k in ("success_mean", "spl_mean", "ne_mean", "ndtw_mean", "n_episodes", "n_failed"):
        print(f"  {k:14s} ray {s_ray['metrics'][k]!r:24s} local {s_local['metrics'][k]!r}")


if __name__ == "__main__":
    main()
