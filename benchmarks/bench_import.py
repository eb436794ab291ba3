"""Scene import: import time and 4-view observation time of a ~500k-triangle house.

A procedural house is exported as a scan-like y-up textured GLB (or vertex-coloured PLY)
with ``tampnav_bench.scenes.export`` and imported twice: with the default triangle budget
(decimated) and with no decimation. Prints the import wall time and the median of the
4-view RGB-D observation (paper rig) for both. Targets (issue 9, this 2-core machine):
import ≤ 60 s, observation ≤ 60 ms.

Run: MUJOCO_GL=egl python benchmarks/bench_import.py [--scene house-gen-v1-small-s0003]
     [--triangles 500000] [--format glb] [--budgets 25000] [--reps 30]
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from dataclasses import replace
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")

import numpy as np  # noqa: E402

from tampnav_bench.scenes.export import export_house  # noqa: E402
from tampnav_bench.scenes.importers import ImportSettings, import_scene  # noqa: E402
from tampnav_bench.scenes.scene import get_scene  # noqa: E402
from tampnav_bench.sim.simulator import Simulator  # noqa: E402


def observe_ms(scene, reps: int) -> float:
    """Median ms of a 4-view RGB-D observation at varied navigable poses."""
    sim = Simulator(scene)
    try:
        rng = np.random.default_rng(0)
        comp = sim.navmap.largest_component()
        poses = [(*sim.navmap.sample_navigable(rng, comp), rng.uniform(-3.14, 3.14))
                 for _ in range(reps)]
        sim.set_pose(*poses[0])
        sim.observe()  # warm-up (context, texture upload)
        times = []
        for p in poses:
            sim.set_pose(*p)
            t0 = time.perf_counter()
            sim.observe()
            times.append(time.perf_counter() - t0)
        return 1000 * float(np.median(times))
    finally:
        sim.close()


def main() -> None:
    """Export, import (decimated and not) and time observations; print the figures."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scene", default="house-gen-v1-small-s0003")
    ap.add_argument("--triangles", type=int, default=500_000)
    ap.add_argument("--format", choices=("glb", "ply"), default="glb")
    ap.add_argument("--budgets", type=int, nargs="+",
                    default=[ImportSettings().triangle_budget],
                    help="triangle budgets to compare (default: ImportSettings' default)")
    ap.add_argument("--reps", type=int, default=30)
    args = ap.parse_args()
    house = get_scene(args.scene)
    with tempfile.TemporaryDirectory() as d:
        mesh = Path(d) / f"house.{args.format}"
        t0 = time.perf_counter()
        st = export_house(house, mesh, target_triangles=args.triangles)
        print(f"export {args.scene} → {mesh.suffix}: {st['triangles']} triangles, "
              f"{st['bytes'] / 1e6:.1f} MB, {time.perf_counter() - t0:.1f} s")
        rows = []
        runs = [(f"budget {b}", b) for b in args.budgets] + [("undecimated", 10**9)]
        for label, budget in runs:
            s = replace(ImportSettings(), triangle_budget=budget)
            t0 = time.perf_counter()
            (lv,) = import_scene(mesh, out=Path(d) / label.replace(" ", "_"), settings=s)
            t_imp = time.perf_counter() - t0
            ms = observe_ms(lv.scene, args.reps)
            n = lv.scene.manifest["import_stats"]["visual_triangles"]
            rows.append((label, n, t_imp, ms))
            print(f"{label:>13}: {n:>8} visual triangles, import {t_imp:5.1f} s, "
                  f"4-view observation median {ms:5.1f} ms")
        ms0 = observe_ms(house, args.reps)
        print(f"{'procedural':>13}: original {args.scene}, observation median {ms0:5.1f} ms")
        print(f"observation speed-up from decimation (first budget): "
              f"{rows[-1][3] / rows[0][3]:.2f}x; vs the procedural original: "
              f"{rows[0][3] / ms0:.2f}x (targets: import ≤ 60 s, observation ≤ 60 ms)")


if __name__ == "__main__":
    main()
