#!/usr/bin/env bash
# Every run behind reports/proc-v1-val_unseen/ and reports/openai-devserver-smoke/, in the
# order they were made, then the reports. About 3 h of CPU on a 2-core machine; every
# command resumes where it stopped if rerun (same --out).
set -euo pipefail
R=runs/r2r-proc-v1/val_unseen
X=runs/rxr-proc-v1/val_unseen
W="--workers 2 --no-progress"

# Full val_unseen (1,839 episodes): baselines and TAMP-Nav (reference backend) per strategy.
for p in oracle random blind; do
  tampnav-bench run --policy $p --split val_unseen $W --out $R/$p
done
for r in auto dense fixed; do
  tampnav-bench run --policy tampnav --reasoning $r --split val_unseen $W --out $R/tampnav-$r
done
# Seeded samples spread over all 11 houses (--sample-seed 0).
for p in forward oracle-atomic; do
  tampnav-bench run --policy $p --split val_unseen --sample 100 $W --out $R/$p-sample100
done
tampnav-bench depth-noise --sigma 0 0.05 0.1 0.2 --policy oracle --split val_unseen \
  --sample 100 $W --out $R/depth-noise-oracle-sample100
tampnav-bench depth-noise --sigma 0 0.05 0.1 0.2 --policy tampnav --reasoning auto \
  --split val_unseen --sample 300 $W --out $R/depth-noise-tampnav-sample300
tampnav-bench run --policy tampnav --reasoning never --split val_unseen --sample 300 $W \
  --out $R/tampnav-never-sample300
# σ = 0.2 on the full split. Its σ = 0 run is the full auto run above (same config, seed and
# episodes): copied in, the sweep reuses it (the harness checks the config matches).
mkdir -p $R/depth-noise-tampnav-full
[ -e $R/depth-noise-tampnav-full/sigma_0 ] || cp -r $R/tampnav-auto $R/depth-noise-tampnav-full/sigma_0
tampnav-bench depth-noise --sigma 0 0.2 --policy tampnav --reasoning auto --split val_unseen $W \
  --out $R/depth-noise-tampnav-full
# RxR-style (rxr-proc-v1 val_unseen) samples for the RxR columns of the main table.
for p in oracle blind tampnav; do
  tampnav-bench run --policy $p --benchmark rxr-proc-v1 --split val_unseen --sample 200 $W \
    --out $X/$p-sample200
done

tampnav-bench report $R/tampnav-auto $R/tampnav-fixed $R/tampnav-dense $R/oracle $R/random \
  $R/blind $R/forward-sample100 $R/oracle-atomic-sample100 $R/tampnav-never-sample300 \
  $R/depth-noise-oracle-sample100/sigma_* $R/depth-noise-tampnav-sample300/sigma_* \
  $R/depth-noise-tampnav-full/sigma_0.2 \
  $X/oracle-sample200 $X/blind-sample200 $X/tampnav-sample200 \
  --title "tampnav-bench: proc-v1 val_unseen" --out reports/proc-v1-val_unseen

# TAMP-Nav through the OpenAI-compatible backend against the scripted local server: a prose
# answer every 4th step (format failure, retried, then the fallback), no answers after 50
# requests (those episodes fail with the reason; the run completes).
python -m tampnav_bench.agents.tampnav.devserver --port 8011 --garbage-every 4 --hang-after 50 &
SERVER=$!
trap 'kill $SERVER' EXIT
sleep 1
tampnav-bench run --policy tampnav --backend openai --model fake \
  --base-url http://127.0.0.1:8011/v1 --split val_unseen --limit 12 --workers 1 --no-progress \
  --out $R/tampnav-openai-devserver-limit12
tampnav-bench report $R/tampnav-openai-devserver-limit12 \
  --title "TAMP-Nav via --backend openai against the scripted test server" \
  --out reports/openai-devserver-smoke
