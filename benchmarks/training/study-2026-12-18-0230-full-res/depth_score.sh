#!/usr/bin/env bash
# one DispNet scored: the fp32 export of a checkpoint (or a model folder as it is, at its default precision), then undemon-eval depth on
# the held-out, heldout-wide and heldout-close drives, the real KITTI frame, and the far-field bias probe on the
# held-out drives, into OUT/; skips what is done
#   depth_score.sh CKPT|MODEL_DIR OUT   (REAL_ROOT: the real KITTI frame's folder, 3D-object layout)
set -uo pipefail
ck=${1:?CKPT}; o=${2:?OUT}
real=${REAL_ROOT:?the folder of the real KITTI frame in the 3D-object layout}
cd /work/main
[ -f "$o/done" ] && exit 0
mkdir -p "$o"
if [ -d "$ck" ]; then model=$ck; else
  nice -n 15 undemon-export "$ck" --out "$o/model" > "$o/export.txt" 2>&1 || { echo "export failed: $ck"; exit 1; }
  model=$o/model
fi
for set in heldout heldout-wide heldout-close; do
  nice -n 15 undemon-eval depth --data /work/data4/$set --split /work/data4/$set/eval_frames.txt --gt-source png \
    --model "$model" --json "$o/depth_$set.json" 2>&1 | grep -v "^depth: [0-9]*/" > "$o/depth_$set.txt"
done
nice -n 15 python benchmarks/real_frame.py "$real" 000008 --model "$model" --out "$o/real_kitti_000008" \
  > "$o/real_kitti_000008.stdout.txt" 2>&1
nice -n 15 python benchmarks/depth-bias-2026-12-18/bias_probe.py /work/data4/heldout /work/data4/heldout/eval_frames.txt \
  --model "$model" > "$o/bias_heldout.txt" 2>&1 && date -u +%FT%TZ > "$o/done"
