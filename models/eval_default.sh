#!/usr/bin/env bash
# Held-out evaluation of a model folder (models/README.md quotes these outputs).
# Usage: models/eval_default.sh MODEL_DIR WORK_DIR OUT_DIR
#   WORK_DIR holds synth/, heldout/ and heldout-wide/ as models/build_default.sh (or the README's
#   undemon-synth commands) make them; every frame of every held-out drive is scored.
# Writes OUT_DIR/*.txt (what each command printed) and OUT_DIR/*.json, plus figures in OUT_DIR/.
# BASELINES=0: the model's own depth and pose files only (no row-mean and motion baselines, no
# figures; WORK_DIR then needs no synth/): what benchmarks/training_study_eval.sh scores arms with.
# SETS: the held-out folders of WORK_DIR to score (default "heldout heldout-wide").
set -euo pipefail
model=$1; work=$2; out=$3; baselines=${BASELINES:-1}
bench=$(cd "$(dirname "$0")/../benchmarks" && pwd)
mkdir -p "$out"
run() { local name=$1; shift; echo "\$ $*" > "$out/$name.txt"; "$@" >> "$out/$name.txt" 2>&1; }

for set in ${SETS:-heldout heldout-wide}; do
  # every frame of every drive of the set (none is inside an obstacle: clean_split drops 0)
  split="$work/$set/eval_frames.txt"
  "$bench/eval_frames.sh" "$work/$set"
  run "depth_$set" undemon-eval depth --data "$work/$set" --split "$split" --model "$model" --gt-source png \
    --json "$out/depth_$set.json"
  if [ "$baselines" = 1 ]; then
    python "$bench/row_mean_baseline.py" "$work/synth" "$work/rowmean_$set.npz" --test-root "$work/$set" --split "$split"
    run "depth_${set}_rowmean" undemon-eval depth --data "$work/$set" --split "$split" --pred "$work/rowmean_$set.npz" \
      --gt-source png --json "$out/depth_${set}_rowmean.json"
  fi
  for seq in $(ls "$work/$set/sequences"); do
    gt="$work/$set/poses/$seq.txt"
    run "pose_${set}_$seq" undemon-eval pose --gt "$gt" --seq-dir "$work/$set/sequences/$seq" --model "$model" \
      --snippet 3 --json "$out/pose_${set}_$seq.json" --plot "$out/trajectory_${set}_$seq.png"
    [ "$baselines" = 1 ] || continue
    python "$bench/pose_baselines.py" "$gt" "$work/baselines/$set/$seq" --speed-from "$work/synth"
    for b in zero_motion constant_speed; do
      run "pose_${set}_${seq}_$b" undemon-eval pose --gt "$gt" --pred "$work/baselines/$set/$seq/$b.txt" --snippet 3 \
        --json "$out/pose_${set}_${seq}_$b.json"
    done
  done
  [ "$baselines" = 1 ] || continue
  python "$bench/heldout_figure.py" "$work/$set/sequences/00" "$out/figure_${set}_00.png" --model "$model"
done
echo "wrote $out"
