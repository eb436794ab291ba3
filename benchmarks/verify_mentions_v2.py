"""Re-check every claim of every instruction of an instr-gen-v2 benchmark split.

    python benchmarks/verify_mentions_v2.py --benchmark r2r-proc-v2 --split val_unseen

Positions come from the split's ``*_gt.json.gz`` locations (the path the text describes),
the start heading from the episode; prints the number of instructions that fail and the
first problems. Exit status 1 when any fails.
"""

from __future__ import annotations

import argparse
import sys

import numpy as np

from tampnav_bench.episodes.benchmarks import get_benchmark
from tampnav_bench.episodes.frames import habitat_to_mujoco_pos
from tampnav_bench.episodes.instructions import HouseView
from tampnav_bench.episodes.instructions_v2 import verify_mentions_v2
from tampnav_bench.scenes.scene import get_scene


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--benchmark", required=True, help="benchmark id or folder")
    ap.add_argument("--split", required=True)
    args = ap.parse_args(argv)
    bench = get_benchmark(args.benchmark)
    eps, gts = bench.episodes(args.split), bench.ground_truth(args.split)
    views: dict[str, HouseView] = {}
    failed, shown = 0, 0
    for e in eps:
        if e.scene_id not in views:
            views[e.scene_id] = HouseView.from_scene(get_scene(e.scene_id))
        locs = habitat_to_mujoco_pos(np.asarray(gts[str(e.episode_id)].locations, dtype=float))
        yaw = e.start_yaw_mj
        problems = verify_mentions_v2(views[e.scene_id], locs, yaw, e.instruction.instruction_text,
                                      e.info["mentions"], bench.style)
        if problems:
            failed += 1
            if shown < 10:
                shown += 1
                print(f"episode {e.episode_id}: {problems[:3]}")
    print(f"{bench.benchmark_id} {args.split}: {failed} of {len(eps)} instructions fail "
          f"verify_mentions_v2")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
