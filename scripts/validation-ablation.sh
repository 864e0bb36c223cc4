#!/usr/bin/env bash
# The validation ablation (issue 21, item 2): racing validation checks
# against today's schedule (greedy checks of 20 episodes every 30 training
# episodes, all played), on plain DQN under `--protocol lunarlab`, training
# seeds 0..9. Today's schedule is the committed results/full (experiment
# `lunarlab-dqn`): plain DQN trains the same bits under either schedule,
# since a check touches no training state, so only the candidates train.
# An interrupted run resumes where it stopped.
#
#   bash scripts/validation-ablation.sh [OUT]     # about 1 h on 2 shared cores
#
# Steps:
#   1. full-check traces of training seeds 100 and 101 (never a test
#      episode), on which the racing constants were chosen:
#        python3 scripts/validation-race-sim.py OUT/trace-dqn-10[01].csv
#   2. the candidates on seeds 0..9 (SEEDS overrides):
#        race       validation.race.first=5, validation.race.z=2, every 30
#        race-60    the same, every 60 training episodes
#   3. the table: scripts/validation-ablation.py (results/validation/README.md).
set -euo pipefail
out=${1:-runs/validation}
bin=${LUNARLAB:-target/release/lunarlab}
trace=${TRACE:-target/release/examples/validation_trace}
seeds=${SEEDS:-0..10}
mkdir -p "$out"
cargo build --release -q -p lunarlab-cli
cargo build --release -q -p lunarlab-train --example validation_trace
for preset in dqn table1-q-learning; do
  for seed in 100 101; do
    csv="$out/trace-$preset-$seed.csv"
    [ -f "$csv" ] || nice -n 10 "$trace" "$preset" "$seed" "$csv"
  done
done
train() {
  local name=$1
  shift
  if [ -f "$out/$name/run.toml" ]; then
    nice -n 10 "$bin" train --resume "$out/$name" --jobs 2
  else
    nice -n 10 "$bin" train --preset dqn --protocol lunarlab --seeds "$seeds" --jobs 2 \
      --set validation.race.first=5 --set validation.race.z=2.0 "$@" --out "$out/$name"
  fi
}
train race --set validation.every=30
train race-60 --set validation.every=60
python3 scripts/validation-ablation.py --today results/full/data \
  --run "racing (first 5, z 2), every 30=$out/race" \
  --run "racing (first 5, z 2), every 60=$out/race-60" \
  --trace "$out/trace-dqn-100.csv" --trace "$out/trace-dqn-101.csv" \
  --csv "$out/ablation-seeds.csv"
