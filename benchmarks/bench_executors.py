"""Executor throughput (oracle, episodes/min) and scheduling overhead per episode.

Usage::

    nice python benchmarks/bench_executors.py [--n 40] [--noop 200] [--repeats 3]

* Throughput: ``oracle`` on ``--n`` sampled r2r-proc-v1 val_unseen episodes with the inline
  executor (1 process), the local process pool (2 workers) and Ray (a private local
  instance, 2 CPUs), wall time including start-up (pool spawn, ``ray.init``), median of
  ``--repeats`` runs, the executors interleaved.
* Overhead: ``--noop`` jobs whose worker returns at once, through the local pool and Ray:
  start-up (first result) and the per-job cost after it (median of repeats). This is what
  the executor adds to every episode, independent of the policy.
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from pathlib import Path


class NoopFactory:
    """Builds a worker that returns its job (picklable; importable by spawned workers)."""

    def __call__(self):
        return _noop


def _noop(job):
    return job


def time_noop(executor, n: int) -> tuple[float, float]:
    """(seconds to the first result, seconds per job after it)."""
    t0 = time.perf_counter()
    first = None
    count = 0
    for _ in executor.run(NoopFactory(), list(range(n)), key=lambda j: j):
        count += 1
        if first is None:
            first = time.perf_counter()
    end = time.perf_counter()
    assert count == n
    return first - t0, (end - first) / max(1, n - 1)


def time_run(executor: str, workers: int, n: int) -> float:
    from tampnav_bench.harness.config import RunConfig
    from tampnav_bench.harness.run import run

    cfg = RunConfig(policy="oracle", benchmark="r2r-proc-v1", split="val_unseen", sample=n,
                    seed=0, workers=workers, executor=executor)
    with tempfile.TemporaryDirectory() as d:
        t0 = time.perf_counter()
        s = run(cfg, Path(d) / "r", progress=False)
        dt = time.perf_counter() - t0
    assert s["metrics"]["n_episodes"] == n and s["metrics"]["n_failed"] == 0
    return dt


def main() -> None:
    from tampnav_bench.harness.executor import LocalExecutor
    from tampnav_bench.harness.ray_executor import RayExecutor

    ap = argparse.ArgumentParser()
    ap.add_argument("--n", type=int, default=40)
    ap.add_argument("--noop", type=int, default=200)
    ap.add_argument("--repeats", type=int, default=3)
    a = ap.parse_args()
    print(f"throughput, oracle, {a.n} episodes of r2r-proc-v1 val_unseen (median of "
          f"{a.repeats}, wall time incl. start-up):")
    rates = {}
    kinds = (("inline (1 proc)", "inline", 1), ("local pool (2)", "local", 2),
             ("ray local (2 CPUs)", "ray", 2))
    walls: dict[str, list[float]] = {name: [] for name, _, _ in kinds}
    for _ in range(a.repeats):  # interleaved, so a change in machine load hits all alike
        for name, ex, w in kinds:
            walls[name].append(time_run(ex, w, a.n))
    for name, _, _ in kinds:
        wall = statistics.median(walls[name])
        rates[name] = a.n / wall * 60
        print(f"  {name:20s} {wall:7.1f} s  {rates[name]:6.1f} episodes/min  "
              f"(runs: {', '.join(f'{x:.1f}' for x in walls[name])} s)")
    print(f"  ray / local pool: {rates['ray local (2 CPUs)'] / rates['local pool (2)']:.2f}×")
    print(f"scheduling overhead, {a.noop} no-op jobs (median of {a.repeats}):")
    for name, make in (("local pool (2)", lambda: LocalExecutor(2)),
                       ("ray local (2 CPUs)", lambda: RayExecutor(workers=2))):
        res = [time_noop(make(), a.noop) for _ in range(a.repeats)]
        start = statistics.median(r[0] for r in res)
        per = statistics.median(r[1] for r in res)
        print(f"  {name:20s} start-up {start:5.2f} s, then {per * 1e3:6.2f} ms per episode")


if __name__ == "__main__":
    main()
