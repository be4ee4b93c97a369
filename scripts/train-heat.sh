#!/usr/bin/env bash
# The shipped network's whole training recipe (`pretrained/MODEL_CARD.md`): eight runs, each
# warm-started from the one before, about 3.9 hours on the project's 2-core machine (the last
# trains the far-field head alone on the finished U-net).
#
#   scripts/train-heat.sh            (or: make train)
#   RUNS=DIR OUT=FILE scripts/train-heat.sh
#
# Every run keeps its checkpoints in $RUNS/<name> (default runs/recipe). Run the script again
# after an interruption, on this machine or another: a finished run is skipped (its weights
# are there), an unfinished one resumes from its last checkpoint (`heatplan train --resume`,
# the same options), and the rest start in turn. The last run's weights go to $OUT (default
# $RUNS/heat.bpk); copy them to pretrained/heat.bpk and rebuild to ship them. $RUNS is ignored
# by git; to go on on another machine, commit the running run's latest checkpoint directory
# (its state.json and the files it names) and remove it once the weights are in pretrained/.
set -euo pipefail
cd "$(dirname "$0")/.."
RUNS="${RUNS:-runs/recipe}"
OUT="${OUT:-$RUNS/heat.bpk}"
H="${HEATPLAN:-target/release/heatplan}"
[ -n "${HEATPLAN:-}" ] || cargo build --release --quiet

# name | warm start (a run's name, or - for none) | options
STAGES=(
  "heat-equivariant|-|--steps 5000 --lr 2e-3 --warmup 100 --family-share 0.4 --seed 0"
  "heat-mirror-ft|heat-equivariant|--steps 1500 --lr 5e-4 --warmup 50 --family-share 0.2 --seed 1"
  "heat-far|heat-mirror-ft|--far-field-cap 3 --steps 2500 --lr 5e-4 --warmup 50 --family-share 0.4 --seed 2"
  "heat-far-shift|heat-far|--far-field-cap 3 --shift-share 0.5 --steps 1500 --lr 2e-4 --warmup 50 --family-share 0.4 --seed 4 --val-every 150"
  "heat-far-shift3|heat-far-shift|--far-field-cap 3 --shift-share 0.5 --steps 2500 --lr 2e-4 --warmup 50 --family-share 0.4 --seed 8 --val-every 250"
  "heat-under-walls|heat-far-shift3|--far-field-cap 3 --shift-share 0.5 --goal-layer under-walls --steps 3000 --lr 2e-4 --warmup 50 --family-share 0.4 --seed 12 --val-every 300"
  "heat-under-walls-direction-close-long|heat-under-walls|--far-field-cap 3 --shift-share 0.5 --goal-layer under-walls --direction-weight 1 --close-goals 14 --steps 3000 --lr 1e-4 --warmup 50 --family-share 0.5 --seed 16 --val-every 300"
  "heat-far-head-focal1|heat-under-walls-direction-close-long|--far-head --freeze-fields --shift-share 0.5 --steps 3000 --lr 2e-3 --warmup 50 --family-share 0.5 --seed 17 --val-every 500"
)

last=""
for stage in "${STAGES[@]}"; do
  IFS='|' read -r name init options <<<"$stage"
  dir="$RUNS/$name"
  args=(train --mirror-equivariant --batch 8 $options --run-dir "$dir" --out "$dir/final.bpk")
  [ "$init" = - ] || args+=(--init "$RUNS/$init/final.bpk")
  if [ -f "$dir/final.bpk" ] && [ -f "$dir/state.json" ]; then
    echo "== $name: finished ($dir/final.bpk)"
  else
    [ -f "$dir/state.json" ] && args+=(--resume "$dir") && echo "== $name: resuming from $dir" || echo "== $name: starting in $dir"
    "$H" "${args[@]}"
  fi
  last="$dir/final.bpk"
done
[ "$last" -ef "$OUT" ] || cp "$last" "$OUT"
echo "the recipe's network: $OUT"
