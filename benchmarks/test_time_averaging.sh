#!/usr/bin/env bash
# The bundled model with and without test-time averaging (--mirror-average, --both-directions), on
# every held-out set, the real KITTI frame and samples/sequence. Raw outputs in OUT (never overwritten:
# name OUT by date and time); python benchmarks/test_time_table.py OUT builds the table.
#   benchmarks/test_time_averaging.sh MODEL WORK_DIR OUT REAL_ROOT FRAME_ID
#   WORK_DIR holds heldout/, heldout-wide/ and heldout-close/ with eval_frames.txt (models/eval_default.sh)
set -euo pipefail
model=$1; work=$2; out=$3; real=$4; frame=$5
bench=$(cd "$(dirname "$0")" && pwd)
[ -e "$out" ] && { echo "$out exists: name a new folder" >&2; exit 2; }
mkdir -p "$out"
run() { local name=$1; shift; echo "\$ $*" > "$out/$name.txt"; "$@" >> "$out/$name.txt" 2>&1; }
{ date -u +%FT%TZ; lscpu | grep "Model name"; git -C "$bench/.." rev-parse --short HEAD; } > "$out/machine.txt"
sets="heldout heldout-wide heldout-close"
for precision in runtime fp32; do
  m=$model; [ "$precision" = fp32 ] && m=$model/disp.onnx
  for mirror in plain mirror; do
    flag=(); [ "$mirror" = mirror ] && flag=(--mirror-average)
    for set in $sets; do
      run "depth_${set}_${precision}_$mirror" undemon-eval depth --data "$work/$set" --split "$work/$set/eval_frames.txt" \
        --model "$m" --gt-source png --json "$out/depth_${set}_${precision}_$mirror.json" "${flag[@]}"
    done
    run "real_${precision}_$mirror" python "$bench/real_frame.py" "$real" "$frame" --model "$m" \
      --out "$out/real_${precision}_$mirror" "${flag[@]}"
    rm -f "$out/real_${precision}_$mirror.png"
  done
done
for variant in plain both mirror mirror_both; do
  flag=()
  case $variant in both) flag=(--both-directions);; mirror) flag=(--mirror-average);;
    mirror_both) flag=(--mirror-average --both-directions);; esac
  for set in $sets; do
    for seq in $(ls "$work/$set/sequences"); do
      run "pose_${set}_${seq}_$variant" undemon-eval pose --gt "$work/$set/poses/$seq.txt" \
        --seq-dir "$work/$set/sequences/$seq" --model "$model" --snippet 3 --json "$out/pose_${set}_${seq}_$variant.json" \
        "${flag[@]}"
      sed -i '/^odometry: [0-9]*\//d' "$out/pose_${set}_${seq}_$variant.txt"
    done
  done
  run "pose_samples_sequence_$variant" undemon-eval pose --gt "$bench/../samples/sequence/poses_gt.txt" \
    --seq-dir "$bench/../samples/sequence" --model "$model" --snippet 3 --json "$out/pose_samples_sequence_$variant.json" \
    "${flag[@]}"
  sed -i '/^odometry: [0-9]*\//d' "$out/pose_samples_sequence_$variant.txt"
done
echo "wrote $out"
