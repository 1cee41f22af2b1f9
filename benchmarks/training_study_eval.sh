#!/usr/bin/env bash
# Held-out evaluation of one study arm's checkpoint, for benchmarks/training_study_table.py.
#
#   benchmarks/training_study_eval.sh CHECKPOINT OUT WORK [REAL_ROOT FRAME_ID]
#
# WORK holds heldout/ and heldout-wide/ as models/build_default.sh makes them (eval_frames.txt
# there lists every frame). Writes OUT/export.txt, OUT/depth_SET.{txt,json} (every frame, metric,
# no median scaling), OUT/pose_SET_NN.{txt,json} (every drive) and, with a real KITTI frame in the
# 3D-object layout (REAL_ROOT/image_2, velodyne, calib), OUT/real_kitti_FRAME.{txt,json,png}.
# The fp32 export goes to OUT/model (not kept in the repository). Put OUT beside the study's logs
# as ARM.eval/ for the table.
set -euo pipefail
ckpt=${1:?CHECKPOINT}; out=${2:?OUT}; work=${3:?WORK}; real=${4:-}; frame=${5:-000008}
here=$(cd "$(dirname "$0")" && pwd)
mkdir -p "$out"
undemon-export "$ckpt" --out "$out/model" > "$out/export.txt" 2>&1
for set in heldout heldout-wide; do
  undemon-eval depth --data "$work/$set" --split "$work/$set/eval_frames.txt" --model "$out/model" --gt-source png \
    --json "$out/depth_$set.json" > "$out/depth_$set.txt" 2>&1
  for seq in $(ls "$work/$set/sequences"); do
    undemon-eval pose --gt "$work/$set/poses/$seq.txt" --seq-dir "$work/$set/sequences/$seq" --model "$out/model" \
      --snippet 3 --json "$out/pose_${set}_$seq.json" > "$out/pose_${set}_$seq.txt" 2>&1
  done
done
if [ -n "$real" ]; then
  python "$here/real_frame.py" "$real" "$frame" --model "$out/model" --out "$out/real_kitti_$frame" \
    > "$out/real_kitti_$frame.stdout.txt" 2>&1
fi
echo "wrote $out"
