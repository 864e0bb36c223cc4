#!/usr/bin/env bash
# Wall seconds to a greedy validation score of 200 on one core, per seed:
# each seed of `lunarlab train --preset PRESET --protocol lunarlab` trained
# again, pinned to core 0, with its env-step budget cut at the check where
# its study run (STUDY, a run folder of the same preset and checks) first
# reached 200 in a full check; the whole command is timed (start-up, the
# controller's episodes, pretraining, training and that check, one held-out
# episode). Seeds that never reached 200 are listed as such.
#
#   bash scripts/continuous-wall-to-200.sh sac-guided runs/sac-guided-early OUT.csv [SETS...]
set -euo pipefail
preset=$1 study=$2 out=$3
shift 3
lunarlab=${LUNARLAB:-target/release/lunarlab}
echo "seed,env_steps_to_200,wall_seconds" > "$out.tmp"
for seed_dir in "$study"/seed-*; do
  seed=${seed_dir##*-}
  first=$(awk -F, 'NR > 1 && $5 == "" && $3 >= 200 { print $2; exit }' "$seed_dir/validation.csv")
  if [ -z "$first" ]; then
    echo "$seed,," >> "$out.tmp"
    continue
  fi
  dir=$(mktemp -d)
  start=$(date +%s.%N)
  taskset -c 0 "$lunarlab" train --preset "$preset" --protocol lunarlab --seeds "$seed" \
    --set "stop.env_steps=$((first - 1))" "${@/#/--set=}" --eval-episodes 1 --out "$dir/run" > /dev/null
  end=$(date +%s.%N)
  got=$(awk -F, 'NR > 1 && $5 == "" && $3 >= 200 { print $2; exit }' "$dir/run/seed-$seed/validation.csv")
  [ "$got" = "$first" ] || { echo "seed $seed: reached 200 at ${got:-never}, not $first" >&2; exit 1; }
  echo "$seed,$first,$(echo "$end - $start" | bc)" >> "$out.tmp"
  rm -rf "$dir"
done
mv "$out.tmp" "$out"
cat "$out"
