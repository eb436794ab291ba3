"""Simulator speed figures (run by hand; prints medians from one run).

Usage::

    MUJOCO_GL=egl python benchmarks/bench_sim.py [--reps 30] [--seed 3] [--generator house-gen-v2]
        [--observe-only]

Figures: one observation of a large house (4 views × RGB + depth, 280×280) with the fast
renderer vs the naive ``mujoco.Renderer`` path, the semantic pass, one ~2 m controller
action, geodesic field and query cost, and scene build time per size class (cold, and the
cached load).
"""

from __future__ import annotations

import argparse
import os
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np

os.environ.setdefault("MUJOCO_GL", "egl")


def median_ms(fn, reps: int) -> float:
    times = []
    for _ in range(reps):
        t = time.perf_counter()
        fn()
        times.append((time.perf_counter() - t) * 1000)
    return statistics.median(times)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--reps", type=int, default=30)
    ap.add_argument("--seed", type=int, default=3)
    ap.add_argument("--generator", default="house-gen-v1",
                    help="house generator (house-gen-v2 adds per-room light slots)")
    ap.add_argument("--observe-only", action="store_true",
                    help="only the large house and its observation figures")
    args = ap.parse_args()

    from tampnav_bench.scenes.procgen import HOUSE_GENERATORS
    from tampnav_bench.scenes.scene import build_scene, load_scene
    from tampnav_bench.sim.renderer import NaiveRenderer
    from tampnav_bench.sim.simulator import Simulator

    tmp = Path(tempfile.mkdtemp(prefix="tampnav-bench-"))
    print(f"# scene build (seed {args.seed}); cold = generate + MJCF + navmap, cached = load")
    built = {}
    generate_house = HOUSE_GENERATORS[args.generator]
    for size in ("large",) if args.observe_only else ("tiny", "small", "medium", "large"):
        t = time.perf_counter()
        spec = generate_house(args.seed, size)
        path = build_scene(spec, tmp / spec.scene_id)
        cold = time.perf_counter() - t
        t = time.perf_counter()
        scene = load_scene(path)
        cached = time.perf_counter() - t
        built[size] = scene
        print(f"{size:>6}: {len(spec.rooms):2d} rooms {len(spec.objects):3d} objects  "
              f"cold {cold:6.2f} s  cached load {cached * 1000:6.1f} ms")

    scene = built["large"]
    sim = Simulator(scene)
    nav = sim.navmap
    print(f"\n# large house {scene.scene_id}: {sim.model.ngeom} geoms in the model, navmap "
          f"{nav.shape[1]}x{nav.shape[0]} cells at {nav.cell} m")
    rng = np.random.default_rng(0)
    comp = nav.largest_component()
    poses = [(*nav.sample_navigable(rng, component=comp), rng.uniform(-np.pi, np.pi))
             for _ in range(args.reps)]

    def cycle(fn):
        it = iter(poses * 4)

        def run():
            sim.set_pose(*next(it))
            if sim._room_lights is not None:  # what observe() does before rendering
                sim._room_lights.place(sim.model, sim.data, sim.pose()[:2])
            fn()

        return run

    fast = median_ms(cycle(lambda: sim.renderer.render(sim.data)), args.reps)
    sem = median_ms(cycle(lambda: sim.renderer.render(sim.data, semantic=True)), args.reps)
    naive_r = NaiveRenderer(sim.model, sim.rig)
    naive = median_ms(cycle(lambda: naive_r.render(sim.data)), args.reps)
    naive_r.close()
    naive_r = NaiveRenderer(sim.model, sim.rig, msaa=True)
    naive_msaa = median_ms(cycle(lambda: naive_r.render(sim.data)), args.reps)
    naive_r.close()
    print(f"observation RGB+depth, fast path : {fast:7.1f} ms (median of {args.reps})")
    print(f"naive mujoco.Renderer, no MSAA   : {naive:7.1f} ms  -> speed-up {naive / fast:.2f}x "
          f"(same settings; the method alone)")
    print(f"naive mujoco.Renderer, defaults  : {naive_msaa:7.1f} ms  -> speed-up "
          f"{naive_msaa / fast:.2f}x (model default 4x MSAA, as a user gets it)")
    print(f"observation + semantic pass      : {sem:7.1f} ms")
    if args.observe_only:
        sim.close()
        return

    # Controller: ~2 m point-goal actions between random navigable points.
    times, sim_times, status = [], [], []
    for x, y, yaw in poses:
        sim.set_pose(x, y, yaw)
        for _ in range(20):
            a = rng.uniform(0, 2 * np.pi)
            goal = np.array([x + 2 * np.cos(a), y + 2 * np.sin(a)])
            if nav.is_navigable(goal) and nav.component(goal) == comp:
                break
        t = time.perf_counter()
        out = sim.go_to(np.array([*goal, 0.0]))
        times.append((time.perf_counter() - t) * 1000)
        sim_times.append(out.sim_time)
        status.append(out.status)
    print(f"controller action ~2 m           : {statistics.median(times):7.1f} ms wall, "
          f"{statistics.median(sim_times):.2f} s simulated (median); "
          f"reached {status.count('reached')}/{len(status)}")

    goals = [nav.sample_navigable(rng, component=comp) for _ in range(args.reps)]
    it = iter(goals)
    # Distinct random goals, so the per-goal field cache never hits.
    field_ms = median_ms(lambda: nav.distance_field(next(it)), args.reps)
    field = nav.distance_field(goals[0])
    pts = [nav.sample_navigable(rng, component=comp) for _ in range(1000)]
    t = time.perf_counter()
    for p in pts:
        field.value(p)
    query_us = (time.perf_counter() - t) / len(pts) * 1e6
    t = time.perf_counter()
    for p in pts[:50]:
        field.path_from(p)
    path_ms = (time.perf_counter() - t) / 50 * 1000
    print(f"geodesic field (FMM, whole house): {field_ms:7.1f} ms")
    print(f"geodesic query from a field      : {query_us:7.1f} µs")
    print(f"shortest path from a field       : {path_ms:7.1f} ms")
    sim.close()


if __name__ == "__main__":
    main()
