#!/usr/bin/env bash
# The fair test of guidance from gymnasium's landing controller (issue 20):
# every row under `--protocol lunarlab` (500,000 env steps, guide steps
# included; greedy checks of 20 validation episodes every 30 episodes; the
# best-validated weights evaluated on 100 held-out test episodes per seed),
# on training seeds 0..9. An interrupted study resumes where it stopped.
#
#   bash scripts/guide-study.sh [OUT] [ROW ...]   # all rows: about 2 h on 2 cores
#   python3 scripts/guide-report.py study [OUT]   # the tables, verdicts and figure
#
# SEEDS (default 0..10) and SETS (`--set` overrides, space-separated) change
# the seeds and budget: the choice of `dqn-guided` ran
#   SEEDS=100..102 SETS=stop.env_steps=200000 bash scripts/guide-study.sh runs/guide-sweep \
#     dqn-demos dqn-guided-explore dqn-jumpstart dqn-strong-demos dqn-strong-guided-explore dqn-strong-jumpstart
set -euo pipefail
out=${1:-runs/guide}
shift || true
bin=${LUNARLAB:-target/release/lunarlab}
seeds=${SEEDS:-0..10}
rows=("$@")
sets=()
for kv in ${SETS:-}; do sets+=(--set "$kv"); done
if [ ${#rows[@]} -eq 0 ]; then
  rows=(dqn dqn-strong dqn-demos dqn-guided-explore dqn-jumpstart
        dqn-strong-demos dqn-strong-guided-explore dqn-strong-jumpstart double-dqn-paper)
fi
for row in "${rows[@]}"; do
  if [ -f "$out/$row/run.toml" ]; then
    "$bin" train --resume "$out/$row" --jobs 2
  else
    "$bin" train --preset "$row" --protocol lunarlab --seeds "$seeds" --jobs 2 "${sets[@]}" \
      --out "$out/$row"
  fi
done
