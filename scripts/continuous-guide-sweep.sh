#!/usr/bin/env bash
# Issue 29, item 4: how `sac-guided` uses the continuous landing controller,
# chosen on validation episodes of training seeds 100 and up only (never the
# report's seeds 0..9 or its test episodes). Each variant changes the
# preset's [guide] in one way; every check is full (no racing), every 2,500
# env steps, on a shortened budget (the first 25,000 env steps, where the
# teacher's effect and any collapse after it show).
#
#   bash scripts/continuous-guide-sweep.sh [OUT] [VARIANT ...]
#   python3 scripts/guide-report.py fade OUT --md OUT/sweep.md --png OUT/sweep.png
#
# BUDGET (default 25000), SEEDS (default 100..102) and PRESET (default
# sac-guided) change the runs. A variant already in OUT resumes (or is kept,
# if finished).
set -euo pipefail
out=${1:-runs/continuous-guide}
shift || true
bin=${LUNARLAB:-target/release/lunarlab}
budget=${BUDGET:-25000}
seeds=${SEEDS:-100..102}
preset=${PRESET:-sac-guided}
only=" $* "

variants=(
  # The preset: 5 demonstration episodes, 2,000 pretraining updates, a
  # quarter of each batch from them and a Q-filtered cloning weight of 0.4,
  # both fading over 100,000 env steps, SAC's entropy coefficient from 1.
  "preset|"
  # A teacher that stays longer and weighs more: half of each batch, weight
  # 1, both fading over 300,000 env steps.
  "strong-slow|guide.bc_weight=1.0 guide.bc_decay_steps=300000 guide.demo_share=0.5 guide.demo_decay_steps=300000"
  # The entropy coefficient from 0.05 instead of 1: a cloned policy is not
  # pushed at once toward the widest actions.
  "low-alpha|sac.alpha_init=0.05"
  # Both.
  "strong-slow-low-alpha|guide.bc_weight=1.0 guide.bc_decay_steps=300000 guide.demo_share=0.5 guide.demo_decay_steps=300000 sac.alpha_init=0.05"
  # No pretraining: the agent learns from its first step with the teacher's
  # rows and cloning term in its batches.
  "no-pretrain|guide.pretrain_updates=0"
  # The stronger, slower teacher without pretraining (RLPD's start: the
  # demonstrations only as data from the first update on).
  "strong-slow-no-pretrain|guide.bc_weight=1.0 guide.bc_decay_steps=300000 guide.demo_share=0.5 guide.demo_decay_steps=300000 guide.pretrain_updates=0"
  # Cloning everywhere, not only where the critic prefers the teacher.
  "no-filter|guide.q_filter=false"
  # The controller's action proposed beside the agent's at every step, the
  # critics taking the one they value more, the proposals fading over
  # 100,000 env steps (IBRL's proposals, Hu et al. 2023).
  "propose|guide.propose=1.0 guide.propose_decay_steps=100000"
  # Proposals alone: no demonstration buffer, no cloning, no pretraining.
  "propose-only|guide.propose=1.0 guide.propose_decay_steps=100000 guide.demo_episodes=0 guide.demo_share=0 guide.bc_weight=0 guide.q_filter=false guide.pretrain_updates=0"
)

source "$(dirname "$0")/_variants.sh"
# The guidance the variants start from, as sac-guided was first written
# (the preset now holds the chosen variant), so that the sweep's runs stay
# the same whatever the preset says.
first=(guide.demo_episodes=5 guide.demo_share=0.25 guide.demo_decay_steps=100000 guide.bc_weight=0.4
  guide.bc_decay_steps=100000 guide.q_filter=true guide.pretrain_updates=2000 sac.alpha_init=1.0)
train_variants "$bin" "$preset" "$seeds" "$out" "$only" "${variants[@]}" -- \
  "stop.env_steps=$budget" validation.every=0 validation.every_steps=2500 validation.race=false "${first[@]}"
