#!/usr/bin/env bash
# Every command behind reports/world2/ and reports/proc-v2-val_unseen/ (revision 2), in order.
# Each run resumes if rerun (same --out). About 1 h on a 2-core machine.
set -euo pipefail
R=runs/r2r-proc-v2/val_unseen
W="--workers 2 --no-progress"

# Benchmarks (same command, same bytes), then every claim of val_unseen re-checked.
tampnav-bench episodes build --benchmark r2r-proc-v2 --processes 2
tampnav-bench episodes build --benchmark rxr-proc-v2 --processes 2
python benchmarks/verify_mentions_v2.py --benchmark r2r-proc-v2 --split val_unseen
python benchmarks/verify_mentions_v2.py --benchmark rxr-proc-v2 --split val_unseen

# Language and layout figures beside v1 and the real R2R-CE val_unseen (statistics only).
tampnav-bench episodes stats --benchmark r2r-proc-v1 --benchmark r2r-proc-v2 --split val_unseen \
  --language-stats --layout-stats \
  --compare ../shared/data/vlnce/R2R_VLNCE_v1-3_preprocessed/val_unseen/val_unseen.json.gz
tampnav-bench episodes stats --benchmark rxr-proc-v1 --benchmark rxr-proc-v2 --split val_unseen \
  --language-stats

# Full val_unseen runs (1,839 episodes each); TAMP-Nav with the reference backend.
for p in oracle random forward blind tampnav; do
  tampnav-bench run --benchmark r2r-proc-v2 --policy $p --split val_unseen $W --out $R/$p
done
# v1 has forward on a 100-episode sample only (reports/proc-v1-val_unseen): its full run.
tampnav-bench run --benchmark r2r-proc-v1 --policy forward --split val_unseen $W \
  --out runs/r2r-proc-v1/val_unseen/forward

tampnav-bench report $R/oracle $R/random $R/forward $R/blind $R/tampnav \
  --label oracle --label random --label forward --label blind --label tampnav \
  --title 'tampnav-bench: r2r-proc-v2 val_unseen' --out reports/proc-v2-val_unseen
python reports/proc-v2-val_unseen/v1_beside_v2.py

# Figures (views of five houses, furniture variants, layout figures) and the speed figure.
MUJOCO_GL=egl python reports/world2/make_figures.py
MUJOCO_GL=egl python benchmarks/bench_sim.py --observe-only --generator house-gen-v1
MUJOCO_GL=egl python benchmarks/bench_sim.py --observe-only --generator house-gen-v2
