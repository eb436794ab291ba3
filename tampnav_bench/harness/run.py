"""``run``: score a policy on a benchmark split, incrementally, resumably, in parallel.

Flow: resolve the split's episodes → build any missing houses (in this process, with
progress, before workers start) → write ``config.json`` (or check it when resuming) → skip
episodes already in ``episodes.jsonl`` → run the rest on the executor, appending each record
as it finishes → aggregate all records into ``summary.json``.
"""

from __future__ import annotations

import shlex
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from tampnav_bench.errors import EpisodeError
from tampnav_bench.harness.config import RunConfig, environment_versions
from tampnav_bench.harness.episode import EpisodeJob, EpisodeRunner
from tampnav_bench.harness.executor import make_executor
from tampnav_bench.harness.results import RunDir


@dataclass(frozen=True)
class WorkerFactory:
    """Picklable recipe for a worker process: builds the policy and the episode runner."""

    cfg: RunConfig
    out: str

    def __call__(self) -> EpisodeRunner:
        """A fresh runner (one per process)."""
        import os

        os.environ.setdefault("MUJOCO_GL", "egl")
        from tampnav_bench.policies.registry import policy_class

        cls = policy_class(self.cfg.policy)
        kwargs = dict(self.cfg.policy_kwargs)
        observer = None
        if self.cfg.record:
            from tampnav_bench.analysis.recording import EpisodeRecorder

            observer = EpisodeRecorder(Path(self.out) / "recordings")
        return EpisodeRunner(self.cfg, lambda: cls(**kwargs), observer=observer)


def select_jobs(cfg: RunConfig, log=None) -> tuple[list[EpisodeJob], dict[str, Any]]:
    """The episodes a config asks for, as jobs, and a description of the benchmark.

    Episodes come from the config's episode source (committed benchmark or the user's VLN-CE
    files) and are localized onto loadable scenes (imported on first use) before any runs.
    """
    import numpy as np

    from tampnav_bench.episodes.scenes import to_level_mj
    from tampnav_bench.episodes.sources import get_source

    source = get_source(cfg.benchmark, cfg.source_options())
    data = source.load(cfg.split)
    episodes, gt = data.episodes, data.ground_truth
    if cfg.episodes:
        by_id = {e.episode_id: e for e in episodes}
        missing = [i for i in cfg.episodes if i not in by_id]
        if missing:
            raise EpisodeError(f"--episodes: ids not in {cfg.benchmark}/{cfg.split}: "
                               f"{missing[:10]}{' …' if len(missing) > 10 else ''}")
        episodes = [by_id[i] for i in cfg.episodes]
    if cfg.sample is not None:
        rng = np.random.default_rng(cfg.sample_seed)
        pick = np.sort(rng.choice(len(episodes), size=min(cfg.sample, len(episodes)),
                                  replace=False))
        episodes = [episodes[i] for i in pick]
    if cfg.limit is not None:
        episodes = episodes[: cfg.limit]
    episodes = source.localize(episodes, log)
    jobs = [
        EpisodeJob(episode=e, split=cfg.split,
                   reference_dense=(to_level_mj(gt[e.episode_id].locations, e.extra.get(
                       "floor_y", 0.0)) if e.episode_id in gt else None))
        for e in episodes
    ]
    return jobs, {"benchmark": source.describe(data)}


def ensure_scenes(scene_ids: list[str], progress: bool = True) -> None:
    """Build (or rebuild stale cached copies of) every scene the jobs need.

    Done before workers start, so parallel workers never race to build the same house.
    """
    from tqdm import tqdm

    from tampnav_bench.scenes.scene import get_scene, scene_path

    unique = sorted(set(scene_ids))
    missing = sum(scene_path(s) is None and not Path(s).is_dir() for s in unique)
    for sid in tqdm(unique, desc=f"preparing houses ({missing} to build)", unit="house",
                    disable=not progress or not missing):
        get_scene(sid)


def run(cfg: RunConfig, out: Path, *, progress: bool = True) -> dict[str, Any]:
    """Run (or resume) ``cfg`` into ``out``; returns the summary."""
    from tqdm import tqdm

    from tampnav_bench.harness.summary import summarize
    from tampnav_bench.policies.registry import policy_class

    cls = policy_class(cfg.policy)
    jobs, desc = select_jobs(cfg, log=(lambda m: print(m, file=sys.stderr)) if progress
                             else None)
    for note in desc["benchmark"].get("notes", ()):
        print(f"note: {note}", file=sys.stderr)
    rundir = RunDir(out)
    resolved = {
        **desc,
        "versions": environment_versions(),
        "policy": {"name": cfg.policy, "class": f"{cls.__module__}:{cls.__qualname__}",
                   "requires": sorted(cls.requires),
                   "version": getattr(cls, "version", None),
                   "config": _policy_config(cls, cfg.policy_kwargs)},
        "command": shlex.join(["tampnav-bench", *sys.argv[1:]]),
    }
    rundir.prepare(cfg, resolved)
    done = rundir.finished()
    wanted = {j.episode.episode_id for j in jobs}
    todo = [j for j in jobs if j.episode.episode_id not in done]
    todo.sort(key=lambda j: (j.episode.scene_id, j.episode.episode_id))
    ensure_scenes([j.episode.scene_id for j in todo], progress)
    records = [r for k, r in done.items() if k in wanted]
    n_success = sum(bool(r["metrics"].get("success")) for r in records)
    bar = tqdm(total=len(jobs), initial=len(records), desc=f"{cfg.policy} {cfg.split}",
               unit="ep", disable=not progress, dynamic_ncols=True)
    t0 = time.perf_counter()
    try:
        for rec in make_executor(cfg.workers).run(WorkerFactory(cfg, str(out)), todo):
            rundir.append(rec)
            records.append(rec)
            n_success += bool(rec["metrics"].get("success"))
            bar.update(1)
            bar.set_postfix(SR=f"{n_success / len(records):.3f}",
                            failed=sum(r["error"] is not None for r in records))
    finally:
        bar.close()
    summary = summarize(records, cfg)
    summary["wall_time_this_invocation"] = round(time.perf_counter() - t0, 2)
    summary["episodes_expected"] = len(jobs)
    unscored = [j.episode for j in jobs if not j.episode.has_goal]
    if unscored:
        summary["predictions"] = str(_write_predictions(out, desc, records, unscored))
    rundir.write_summary(summary)
    return summary


def _write_predictions(out: Path, desc: dict[str, Any], records: list[dict[str, Any]],
                       episodes: list) -> Path:
    """VLN-CE's leaderboard file for the episodes without a goal (the test split)."""
    from tampnav_bench.episodes.predictions import write_predictions

    by_id = {e.episode_id: e for e in episodes}
    mine = [r for r in records if r["episode_id"] in by_id]
    return write_predictions(out, desc["benchmark"]["style"], mine, by_id)


def _policy_config(cls: type, kwargs: dict[str, Any]) -> dict[str, Any]:
    describe = getattr(cls, "describe_config", None)
    if callable(describe):
        return describe(**kwargs)
    return dict(kwargs)
