#!/usr/bin/env bash
# a model folder on the close held-out streets: depth on every frame, pose of each drive
#   close_eval.sh MODEL_DIR OUT
set -euo pipefail
model=${1:?MODEL_DIR}; out=${2:?OUT}; set=/work/data4/heldout-close
mkdir -p "$out"
if [ ! -f $set/eval_frames.txt ]; then
  for d in $(ls $set/2000_01_01 | grep drive); do
    for i in $(seq 0 149); do echo "2000_01_01/$d $i l"; done
  done > $set/all_frames.txt
  python /work/main/benchmarks/clean_split.py $set $set/all_frames.txt $set/eval_frames.txt
fi
run() { local name=$1; shift; echo "\$ $*" > "$out/$name.txt"; "$@" >> "$out/$name.txt" 2>&1; }
run depth_heldout-close undemon-eval depth --data $set --split $set/eval_frames.txt --model "$model" --gt-source png \
  --json "$out/depth_heldout-close.json"
for seq in $(ls $set/sequences); do
  run pose_heldout-close_$seq undemon-eval pose --gt $set/poses/$seq.txt --seq-dir $set/sequences/$seq --model "$model" \
    --snippet 3 --json "$out/pose_heldout-close_$seq.json"
done
echo "wrote $out"
