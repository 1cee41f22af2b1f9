#!/usr/bin/env bash
# every 1000-step checkpoint of one arm: fp32 export, the real frame and the held-out depth (report only)
#   track.sh ARM RUN_DIR OUT   (REAL_ROOT: the real KITTI frame's folder, 3D-object layout)
set -uo pipefail
arm=$1; run=$2; out=$3
for ck in "$run"/step_*.pt; do
  n=$(basename "$ck" .pt | sed 's/step_0*//')
  [ $((n % 1000)) = 0 ] || continue
  dst=$out/$arm-$(basename "$ck" .pt); [ -f "$dst/depth_heldout.txt" ] && continue
  mkdir -p "$dst"
  undemon-export "$ck" --out /tmp/track-$arm > "$dst/export.txt" 2>&1 || continue
  python benchmarks/real_frame.py "$REAL_ROOT" 000008 --model /tmp/track-$arm --out "$dst/real_kitti_000008" \
    > "$dst/real_kitti_000008.stdout.txt" 2>&1
  echo "\$ undemon-eval depth --data /work/data4/heldout --split /work/data4/heldout/eval_frames.txt --model MODEL --gt-source png" > "$dst/depth_heldout.txt"
  undemon-eval depth --data /work/data4/heldout --split /work/data4/heldout/eval_frames.txt --model /tmp/track-$arm \
    --gt-source png --json "$dst/depth_heldout.json" >> "$dst/depth_heldout.txt" 2>&1
done
