#!/usr/bin/env bash
# Both odometry methods side by side on the held-out drives, with undemon-eval pose --seq-dir (the real CLI).
# Usage: eval_methods.sh DATA_DIR OUT_DIR   (DATA_DIR holds heldout/, heldout-wide/, heldout-close/ as
# undemon-synth DIR --layout both --preset SET --sequences 3|2|3 --frames 150 --height 128 --width 256 --seed 0 makes them)
# MODEL=DIR: a model folder to run instead of the bundled one.
set -euo pipefail
data=$1; out=$2; mkdir -p "$out"
model=(); [ -z "${MODEL:-}" ] || model=(--model "$(cd "$MODEL" && pwd)")
for set in heldout heldout-wide heldout-close; do
  for seq in $(ls "$data/$set/sequences"); do
    for method in network auto geometric; do
      f="$out/pose_${set}_${seq}_$method"
      echo "\$ undemon-eval pose --gt $set/poses/$seq.txt --seq-dir $set/sequences/$seq --method $method --snippet 3" > "$f.txt"
      undemon-eval pose --gt "$data/$set/poses/$seq.txt" --seq-dir "$data/$set/sequences/$seq" --method $method "${model[@]}" \
        --snippet 3 --json "$f.json" >> "$f.txt" 2>&1
    done
  done
done
echo "wrote $out"
