#!/usr/bin/env bash
# The small sweep behind the `dqn-strong` preset: four combinations of
# n-step returns, the dueling head and prioritized replay on the paper's
# Double DQN (Algorithm 2, the best row of the lunarlab protocol), each on
# training seeds 100 and 101 (apart from the report's 0..9), 300,000 env
# steps, judged on the greedy validation episodes only (reset seeds from
# 2^39; the test episodes from 2^40 are never looked at).
#
#   bash scripts/strong-sweep.sh [OUT]   # about 6 minutes on 2 cores
set -euo pipefail
out=${1:-runs/strong-sweep}
bin=${LUNARLAB:-target/release/lunarlab}
common=(--preset double-dqn-paper --protocol lunarlab --seeds 100..102 --jobs 2
        --set stop.env_steps=300000)
declare -A combos=(
  [n3-dueling-per]="n_step=3 dueling=true prioritized.enabled=true"
  [n3-dueling]="n_step=3 dueling=true"
  [n3-per]="n_step=3 prioritized.enabled=true"
  [dueling-per]="dueling=true prioritized.enabled=true"
)
for name in n3-dueling-per n3-dueling n3-per dueling-per; do
  sets=()
  for kv in ${combos[$name]}; do sets+=(--set "$kv"); done
  if [ -d "$out/$name" ]; then
    "$bin" train --resume "$out/$name" --jobs 2
  else
    "$bin" train "${common[@]}" "${sets[@]}" --out "$out/$name"
  fi
done
