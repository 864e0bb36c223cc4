# Sourced by the sweep scripts (scripts/fade-ablation.sh,
# scripts/efficient-sweep.sh, scripts/continuous-guide-sweep.sh): trains each
# variant of a preset into a run folder of its own, resuming one left
# unfinished and keeping one finished.
#
#   train_variants BIN PRESET SEEDS OUT "ONLY" VARIANT... -- SET...
#
# VARIANT is "name|key=value key=value"; ONLY, if not empty, the names to
# train (space-separated); every SET after `--` is a `--set` for every
# variant, before the variant's own.
train_variants() {
  local bin=$1 preset=$2 seeds=$3 out=$4 only=$5
  shift 5
  local variants=()
  while [ $# -gt 0 ] && [ "$1" != "--" ]; do variants+=("$1"); shift; done
  shift || true
  local shared=("$@") v name sets kv
  for v in "${variants[@]}"; do
    name=${v%%|*}
    if [ -n "${only// /}" ] && [[ " $only " != *" $name "* ]]; then continue; fi
    sets=()
    for kv in "${shared[@]}" ${v#*|}; do sets+=(--set "$kv"); done
    if [ -f "$out/$name/summary.json" ]; then
      continue
    elif [ -d "$out/$name" ]; then
      "$bin" train --resume "$out/$name" --jobs 2
    else
      "$bin" train --preset "$preset" --protocol lunarlab --seeds "$seeds" --jobs 2 \
        --eval-episodes 10 "${sets[@]}" --out "$out/$name"
    fi
  done
}
