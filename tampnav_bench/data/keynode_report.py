"""Key-node statistics over a split and the mining figure (paper §2, "Key Node Mining").

``tampnav-bench data keynodes`` drives the oracle over (a seeded sample of) a split, mines
each successful trajectory with :func:`~tampnav_bench.data.keynodes.mine` and writes
``keynodes.jsonl`` (one line per episode: nodes, scores, positions), ``summary.json`` (the
key-node share, as a mean of per-trajectory shares and as nodes over all frames) and
``keynodes_map.png`` (a few episodes on their house maps, like the paper's mining figure).
"""

from __future__ import annotations

import json
import time
from pathlib import Path
from typing import Any

import numpy as np

from tampnav_bench.data.expert import ExpertTrajectory, expert_trajectories, frames_of, world_xy
from tampnav_bench.data.keynodes import KEYNODE_VERSION, KeyNodeConfig, KeyNodes, make_scorer, mine


def episode_line(traj: ExpertTrajectory, kn: KeyNodes) -> dict[str, Any]:
    """The JSONL record of one mined trajectory."""
    return {"episode_id": traj.episode.episode_id, "scene_id": traj.episode.scene_id,
            "frames": len(traj.steps), "share": round(kn.share, 4),
            "xy": [[round(float(c), 3) for c in p] for p in world_xy(traj)],
            "trajectory": traj.record["trajectory"], **kn.to_json()}


def summarize(lines: list[dict[str, Any]], config: KeyNodeConfig, **extra: Any) -> dict[str, Any]:
    """Shares and counts over the mined trajectories."""
    frames = np.array([ln["frames"] for ln in lines], dtype=float)
    nodes = np.array([len(ln["nodes"]) for ln in lines], dtype=float)
    padded = np.array([len(ln["padded"]) for ln in lines], dtype=float)
    n = len(lines)
    return {"version": KEYNODE_VERSION, "config": config.__dict__, "episodes": n,
            "frames": int(frames.sum()),
            "frames_per_episode": round(float(frames.mean()), 3) if n else None,
            "share_mean": round(float((nodes / frames).mean()), 4) if n else None,
            "share_pooled": round(float(nodes.sum() / frames.sum()), 4) if n else None,
            "padded_share_of_nodes": round(float(padded.sum() / max(nodes.sum(), 1)), 4),
            "episodes_with_padding": int((padded > 0).sum()), **extra}


def mine_split(benchmark: str, split: str, out: Path, *, sample: int | None = None,
               sample_seed: int = 0, limit: int | None = None,
               config: KeyNodeConfig | None = None, progress: bool = True
               ) -> dict[str, Any]:
    """Mine a split's expert trajectories into ``out`` (see the module docstring)."""
    from tqdm import tqdm

    config = config or KeyNodeConfig()

    out.mkdir(parents=True, exist_ok=True)
    sem, vis = make_scorer(config.sem), make_scorer(config.vis)
    lines: list[dict[str, Any]] = []
    failed = 0
    t0 = time.perf_counter()
    with (out / "keynodes.jsonl").open("w") as fh:
        trajs = expert_trajectories(benchmark, split, limit=limit, sample=sample,
                                    sample_seed=sample_seed, progress=progress)
        for traj in tqdm(trajs, total=sample or limit, disable=not progress, unit="ep"):
            if not traj.success:
                failed += 1
                continue
            kn = mine(traj.episode.instruction.instruction_text, frames_of(traj), config,
                      sem=sem, vis=vis)
            line = episode_line(traj, kn)
            fh.write(json.dumps(line) + "\n")
            lines.append(line)
    summary = summarize(lines, config, benchmark=benchmark, split=split, sample=sample,
                        sample_seed=sample_seed, limit=limit, expert_failures=failed,
                        scorers={"sem": [sem.name, sem.version, sem.stand_in],
                                 "vis": [vis.name, vis.version, vis.stand_in]},
                        wall_s=round(time.perf_counter() - t0, 1))
    (out / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    return summary


def plot_keynodes(lines: list[dict[str, Any]], path: Path, caption: str | None = None) -> Path:
    """Key nodes of a few episodes on their house maps (greedy ★, padded ◆, other decisions ·)."""
    from tampnav_bench.analysis.plots import draw_basemap, figure, save
    from tampnav_bench.scenes.scene import get_scene

    n = len(lines)
    cols = min(n, 3)
    rows = (n + cols - 1) // cols
    fig, axes = figure(rows, cols, size=(4.2 * cols, 4.0 * rows), squeeze=False)
    for ax, ln in zip(axes.ravel(), lines):
        draw_basemap(ax, get_scene(ln["scene_id"]))
        traj = np.array(ln["trajectory"])
        xy = np.array(ln["xy"])
        ax.plot(traj[:, 0], traj[:, 1], color="#0072B2", lw=1.0, zorder=4)
        ax.scatter(xy[:, 0], xy[:, 1], s=10, color="#0072B2", zorder=5, label="decision")
        g, p = ln["greedy"], ln["padded"]
        ax.scatter(xy[g, 0], xy[g, 1], s=110, marker="*", color="#D55E00", zorder=6,
                   label="key node (greedy)")
        if p:
            ax.scatter(xy[p, 0], xy[p, 1], s=50, marker="D", color="#E69F00", zorder=6,
                       label="key node (padding)")
        for i, (x, y) in enumerate(xy):
            ax.annotate(f"{i}:{ln['score'][i]:.2f}", (x, y), fontsize=5, xytext=(3, 3),
                        textcoords="offset points", zorder=7)
        ax.plot(*traj[0, :2], "o", color="#009E73", ms=5, zorder=6)
        ax.set_title(f"episode {ln['episode_id']}: {len(ln['nodes'])}/{ln['frames']} key nodes",
                     fontsize=7)
        ax.tick_params(labelsize=5)
    for ax in axes.ravel()[n:]:
        ax.axis("off")
    axes.ravel()[0].legend(fontsize=5, loc="lower left")
    return save(fig, path, caption)
