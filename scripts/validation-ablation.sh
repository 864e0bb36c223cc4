#!/usr/bin/env bash
# The validation ablation (issue 21, item 2): racing validation checks
# against today's schedule (every check plays all its episodes), under
# `--protocol lunarlab`: plain DQN on training seeds 0..9, Table 1
# Q-learning on 0..4. Today's schedule is the committed results/full
# (experiments `lunarlab-dqn`, `lunarlab-q-learning`): these agents train
# the same bits under either schedule, since a check touches no training
# state, so only the candidates train. An interrupted run resumes.
#
#   bash scripts/validation-ablation.sh [OUT]     # about 1.5 h on 2 shared cores
#
# Steps:
#   1. full-check traces (every episode of every check) of training seeds
#      100 and 101, never a test episode, on which the racing constants
#      were chosen (scripts/validation-race-sim.py replays racing rules on
#      them exactly); and of seeds 0..3, today's cost on the ablation's
#      own seeds and a check that the code keeps results/full's bits.
#   2. the candidates: racing (first 5, z 2) every 30 training episodes,
#      the same every 60, and the tabular protocol's with racing.
#   3. the tables (results/validation/README.md).
set -euo pipefail
out=${1:-runs/validation}
bin=${LUNARLAB:-target/release/lunarlab}
trace=${TRACE:-target/release/examples/validation_trace}
mkdir -p "$out"
cargo build --release -q -p lunarlab-cli
cargo build --release -q -p lunarlab-train --example validation_trace
for job in dqn:100 dqn:101 table1-q-learning:100 table1-q-learning:101 dqn:0 dqn:1 dqn:2 dqn:3; do
  preset=${job%:*} seed=${job#*:}
  csv="$out/trace-$preset-$seed.csv"
  [ -f "$csv" ] || nice -n 10 "$trace" "$preset" "$seed" "$csv" | tee "$out/trace-$preset-$seed.txt"
done
train() {
  local name=$1 preset=$2 seeds=$3
  shift 3
  if [ -f "$out/$name/run.toml" ]; then
    nice -n 10 "$bin" train --resume "$out/$name" --jobs 2
  else
    nice -n 10 "$bin" train --preset "$preset" --protocol lunarlab --seeds "$seeds" --jobs 2 \
      --set validation.race.first=5 --set validation.race.z=2.0 "$@" --out "$out/$name"
  fi
}
train race dqn 0..10 --set validation.every=30
train race-60 dqn 0..10 --set validation.every=60
train tabular-race table1-q-learning 0..5
python3 scripts/validation-race-sim.py "$out"/trace-dqn-10[01].csv --paired
python3 scripts/validation-race-sim.py "$out"/trace-dqn-10[01].csv --first 5 --z 2.0 --floor 100
python3 scripts/validation-race-sim.py "$out"/trace-table1-q-learning-10[01].csv --first 5 --z 2.0
python3 scripts/validation-ablation.py --today results/full/data \
  --run "racing (first 5, z 2), every 30=$out/race" \
  --run "racing (first 5, z 2), every 60=$out/race-60" \
  --trace "$out"/trace-dqn-0.csv --trace "$out"/trace-dqn-1.csv \
  --trace "$out"/trace-dqn-2.csv --trace "$out"/trace-dqn-3.csv \
  --csv "$out/ablation-dqn.csv" --json "$out/results.json" --json-key dqn
python3 scripts/validation-ablation.py --today results/full/data --experiment lunarlab-q-learning \
  --today-label "today: full checks of 10, every 200" \
  --run "racing (first 5, z 2), every 200=$out/tabular-race" \
  --trace "$out/trace-table1-q-learning-100.csv" --trace "$out/trace-table1-q-learning-101.csv" \
  --csv "$out/ablation-tabular.csv" --json "$out/results.json" --json-key tabular
python3 scripts/validation-curves.py results/full/data lunarlab-dqn "$out/race"
