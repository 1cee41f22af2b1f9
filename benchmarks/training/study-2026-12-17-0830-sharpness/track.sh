#!/usr/bin/env bash
# every 1000-step checkpoint of one arm: fp32 export, held-out depth, the pose step line (unseen + held-out
# drives), the real frame (report only); run at nice 15 beside the arms, and once more after them
#   track.sh ARM RUN_DIR OUT   (REAL_ROOT: the real KITTI frame's folder, 3D-object layout)
set -uo pipefail
arm=$1; run=$2; out=$3
cd /work/main
for ck in "$run"/step_*000.pt; do
  [ -f "$ck" ] || continue
  o=$out/$arm-$(basename "$ck" .pt); [ -f "$o/done" ] && continue
  mkdir -p "$o"
  nice -n 15 undemon-export "$ck" --out "$o/model" > "$o/export.txt" 2>&1 || continue
  nice -n 15 undemon-eval depth --data /work/data4/heldout --split /work/data4/heldout/eval_frames.txt --model "$o/model" \
    --gt-source png --json "$o/depth_heldout.json" > "$o/depth_heldout.txt" 2>&1
  nice -n 15 python benchmarks/pose_generalisation.py --model "$o/model" --set unseen=/work/data5/synth:24,25 \
    --set heldout=/work/data4/heldout:00,01,02 --out "$o/pose.json" > "$o/pose.txt" 2>&1
  nice -n 15 python benchmarks/real_frame.py "$REAL_ROOT" 000008 --model "$o/model" --out "$o/real_kitti_000008" \
    > "$o/real_stdout.txt" 2>&1
  rm -f "$o/real_kitti_000008.png"; date -u +%FT%TZ > "$o/done"
done
