#!/usr/bin/env bash
# The sweep behind the `dqn-efficient` and `dqn-guided-efficient` presets:
# each combination of the data-efficiency options on training seeds 100
# and 101 (apart from the report's 0..9), judged on the greedy validation
# episodes only (reset seeds from 2^39; the test episodes from 2^40 are
# never looked at), then summarised by `scripts/guide-report.py sweep`:
# median env steps to a validation score of 200, and the best and last
# scores.
#
#   bash scripts/efficient-sweep.sh plain [OUT]    # no controller
#   bash scripts/efficient-sweep.sh guided [OUT]   # the controller's demonstrations
#
# A combination already in OUT resumes (or is kept, if finished).
set -euo pipefail
family=${1:?usage: efficient-sweep.sh plain|guided [OUT]}
out=${2:-runs/efficient-sweep-$family}
bin=${LUNARLAB:-target/release/lunarlab}
budget=${BUDGET:-100000}
seeds=${SEEDS:-100..102}

case "$family" in
  plain)
    preset=dqn-efficient
    combos=(
      "r1-lr1e-3|gradient_steps=1 learning_rate=1e-3"
      "r2-lr1e-3|gradient_steps=2 learning_rate=1e-3"
      "r4|gradient_steps=4"
      "r4-eps20k|gradient_steps=4 epsilon_decay_steps=20000"
      "r2-hard500|gradient_steps=2 learning_rate=1e-3 target_update_every=500"
      "r4-sp20k|gradient_steps=4 reset.every_updates=20000 reset.mode=shrink-perturb"
      "r4-eps20k-lr2.5e-4|gradient_steps=4 epsilon_decay_steps=20000 learning_rate=2.5e-4"
      "r2-eps20k-lr1e-3|gradient_steps=2 epsilon_decay_steps=20000 learning_rate=1e-3"
      "r4-eps20k-uniform|gradient_steps=4 epsilon_decay_steps=20000 prioritized.enabled=false"
      "r4-eps30k|gradient_steps=4 epsilon_decay_steps=30000"
      "r8-eps20k-sp40k|gradient_steps=8 epsilon_decay_steps=20000 reset.every_updates=40000 reset.mode=shrink-perturb"
      "r4-sp10k|gradient_steps=4 reset.every_updates=10000 reset.mode=shrink-perturb"
      "r4-eps20k-sp20k|gradient_steps=4 epsilon_decay_steps=20000 reset.every_updates=20000 reset.mode=shrink-perturb"
      "r4-last1-20k|gradient_steps=4 reset.every_updates=20000 reset.mode=last-layers reset.layers=1"
    )
    ;;
  guided)
    preset=dqn-guided-efficient
    combos=(
      "g-mw1|guide.margin_weight=1"
      "g-mw10|guide.margin_weight=10"
      "g-mw10-d20|guide.margin_weight=10 guide.demo_episodes=20"
      "g-mw10-p20k|guide.margin_weight=10 guide.pretrain_updates=20000"
      "g-mw10-r2|guide.margin_weight=10 gradient_steps=2"
      "g-mw10-lr2.5e-4|guide.margin_weight=10 learning_rate=2.5e-4"
      "g-mw10-p20k-lr2.5e-4|guide.margin_weight=10 guide.pretrain_updates=20000 learning_rate=2.5e-4"
      "g-mw10-p20k-sp20k|guide.margin_weight=10 guide.pretrain_updates=20000 reset.every_updates=20000 reset.mode=shrink-perturb"
    )
    ;;
  *) echo "efficient-sweep.sh: unknown family $family (plain or guided)" >&2; exit 2 ;;
esac
only=${ONLY:-}
source "$(dirname "$0")/_variants.sh"
train_variants "$bin" "$preset" "$seeds" "$out" "$only" "${combos[@]}" -- "stop.env_steps=$budget"
python3 scripts/guide-report.py sweep "$out"
