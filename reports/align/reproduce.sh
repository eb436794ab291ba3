#!/bin/bash
# The CPU demonstration of Two-Level GRPO (reports/align/): 3 variants × 3 seeds, then the
# figure and the val_unseen evaluation. Each command resumes if rerun.
set -e
for seed in 0 1 2; do
  for v in full no-guidance trajectory-only; do
    nice tampnav-bench align train --variant $v --seed $seed --iterations 50 \
      --out runs/align/$v-s$seed
  done
done
tampnav-bench align report --runs runs/align/*-s? --out reports/align
python benchmarks/bench_align.py
