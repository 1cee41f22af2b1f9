#!/usr/bin/env bash
# one arm's checkpoints at the paired steps: fp32 export, held-out depth, the yaw probe (held-out drives'
# yaw offsets, t_err, snippet ATE), the real frame; skips what is done
#   pair.sh ARM RUN_DIR OUT STEP...   (REAL_ROOT: the real KITTI frame's folder, 3D-object layout)
set -uo pipefail
arm=$1; run=$2; out=$3; shift 3
here=$(cd "$(dirname "$0")" && pwd)
cd /work/main
for step in "$@"; do
  ck=$(printf "%s/step_%07d.pt" "$run" "$step")
  o=$out/$arm-$step; [ -f "$o/done" ] && continue
  [ -f "$ck" ] || { echo "no $ck"; continue; }
  mkdir -p "$o"
  nice -n 15 undemon-export "$ck" --out "$o/model" > "$o/export.txt" 2>&1 || continue
  nice -n 15 undemon-eval depth --data /work/data4/heldout --split /work/data4/heldout/eval_frames.txt --model "$o/model" \
    --gt-source png --json "$o/depth_heldout.json" > "$o/depth_heldout.txt" 2>&1
  nice -n 15 python "$here/yaw_probe.py" --model "$o/model" --data /work/data4/heldout --json "$o/yaw.json" > "$o/yaw.txt" 2>&1
  nice -n 15 python benchmarks/real_frame.py "$REAL_ROOT" 000008 --model "$o/model" --out "$o/real_kitti_000008" \
    > "$o/real_stdout.txt" 2>&1
  rm -f "$o/real_kitti_000008.png"; date -u +%FT%TZ > "$o/done"
done
