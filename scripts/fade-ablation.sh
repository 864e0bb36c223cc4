#!/usr/bin/env bash
# Issue 28, item 5: why `dqn-guided` (dqn-strong-demos) falls when its
# demonstrations fade (results/guide/validation-curves.png: from about 220
# to about 150 near 100,000 env steps, as the demonstrations' share and the
# large margin's weight reach 0), and what removes the fall. Each variant
# changes one thing; every row runs on training seeds 100..109 and is judged
# on validation episodes only, so the fix is chosen without the test
# episodes. Every check is full (no racing: a raced check keeps the latest
# full check high just when a policy falls), every 2,500 env steps.
#
#   bash scripts/fade-ablation.sh [OUT] [VARIANT ...]
#   python3 scripts/guide-report.py fade OUT --md OUT/fade.md --png OUT/fade.png
#
# BUDGET (default 150000), SEEDS (default 100..110) and PRESET (default
# dqn-guided; dqn-guided-efficient fades the same way) change the runs. A
# variant already in OUT resumes (or is kept, if finished).
set -euo pipefail
out=${1:-runs/fade}
shift || true
bin=${LUNARLAB:-target/release/lunarlab}
budget=${BUDGET:-150000}
seeds=${SEEDS:-100..110}
preset=${PRESET:-dqn-guided}
only=" $* "

variants=(
  # dqn-guided as it is: share 0.5 -> 0 and margin weight 1 -> 0 over 100k.
  "base|"
  # No large margin at all: is it the margin's end?
  "no-margin|guide.margin_weight=0"
  # The margin kept at its weight to the end; the share fades as before.
  "margin-kept|guide.margin_decay_steps=100000000"
  # Demonstrations that never fade within the budget: is it the fading?
  "no-fade|guide.demo_decay_steps=100000000"
  # A slower fade: half the share left at the end of the budget.
  "slow-fade|guide.demo_decay_steps=300000"
  # Without prioritized replay: is it the priorities of the agent's rows
  # once they are the whole batch?
  "uniform|prioritized.enabled=false"
)

source "$(dirname "$0")/_variants.sh"
train_variants "$bin" "$preset" "$seeds" "$out" "$only" "${variants[@]}" -- \
  "stop.env_steps=$budget" validation.every=0 validation.every_steps=2500 validation.race=false
python3 scripts/guide-report.py fade "$out"
