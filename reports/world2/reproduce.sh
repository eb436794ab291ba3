#!/usr/bin/env bash
# Every command behind reports/world2/ and reports/proc-v2-val_unseen/, in order. Each run
# resumes if rerun (same --out). Made on the shared 2-core VM under heavy load from other jobs.
set -euo pipefail
R=runs/r2r-proc-v2/val_unseen
W="--workers 2 --no-progress"

# Benchmarks (same command, same bytes; val_unseen first, then the other splits).
tampnav-bench episodes build --benchmark r2r-proc-v2 --split val_unseen --processes 2
for s in test val_seen train; do tampnav-bench episodes build --benchmark r2r-proc-v2 --split $s; done
for s in val_unseen test val_seen train; do tampnav-bench episodes build --benchmark rxr-proc-v2 --split $s; done

# Language and layout figures beside v1 and the real R2R-CE val_unseen (statistics only).
tampnav-bench episodes stats --benchmark r2r-proc-v1 --benchmark r2r-proc-v2 --split val_unseen \
  --language-stats --layout-stats \
  --compare ../shared/data/vlnce/R2R_VLNCE_v1-3_preprocessed/val_unseen/val_unseen.json.gz

# Seeded 300-episode samples spread over the 11 houses (--sample-seed 0), then full runs.
for p in oracle random blind forward tampnav; do
  tampnav-bench run --benchmark r2r-proc-v2 --policy $p --split val_unseen --sample 300 $W \
    --out $R/$p-sample300
done
for p in oracle random forward blind tampnav; do
  tampnav-bench run --benchmark r2r-proc-v2 --policy $p --split val_unseen $W --out $R/$p  # random, forward: --workers 1 at the end
done

# Figures (views of five houses, furniture variants, layout figures) and the speed figure.
MUJOCO_GL=egl python reports/world2/make_figures.py
MUJOCO_GL=egl python benchmarks/bench_sim.py --observe-only --generator house-gen-v1
MUJOCO_GL=egl python benchmarks/bench_sim.py --observe-only --generator house-gen-v2
