#!/usr/bin/env bash
# Held-out evaluation of one study arm's checkpoint, for benchmarks/training_study_table.py.
#
#   benchmarks/training_study_eval.sh CHECKPOINT OUT WORK [REAL_ROOT FRAME_ID]
#
# WORK holds heldout/ and heldout-wide/ as models/build_default.sh makes them. The held-out
# depth (every frame, metric, no median scaling) and pose (every drive) are models/eval_default.sh's
# with BASELINES=0: OUT/depth_SET.{txt,json}, OUT/pose_SET_NN.{txt,json}, trajectory plots, and
# the heldout depth split at the horizon (OUT/horizon_heldout.{txt,json}). With a
# real KITTI frame in the 3D-object layout (REAL_ROOT/image_2, velodyne, calib) also
# OUT/real_kitti_FRAME.{txt,json,png}. The fp32 export goes to OUT/model (not kept in the
# repository). Put OUT beside the study's logs as ARM.eval/ for the table.
set -euo pipefail
ckpt=${1:?CHECKPOINT}; out=${2:?OUT}; work=${3:?WORK}; real=${4:-}; frame=${5:-000008}
here=$(cd "$(dirname "$0")" && pwd)
mkdir -p "$out"
undemon-export "$ckpt" --out "$out/model" > "$out/export.txt" 2>&1
BASELINES=0 "$here/../models/eval_default.sh" "$out/model" "$work" "$out" > /dev/null
python "$here/horizon_split.py" "$work/heldout" "$work/heldout/eval_frames.txt" --model "$out/model" \
  --out "$out/horizon_heldout.json" > "$out/horizon_heldout.txt" 2>&1
if [ -n "$real" ]; then
  python "$here/real_frame.py" "$real" "$frame" --model "$out/model" --out "$out/real_kitti_$frame" \
    > "$out/real_kitti_$frame.stdout.txt" 2>&1
fi
echo "wrote $out"
