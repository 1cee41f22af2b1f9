#!/usr/bin/env bash
# the int8 step of the rule: the final exported as the bundled model is (OpenVINO int8 depth, calibrated on the
# 26 first training drives, 64 frames), then its held-out depth and the real frame in that form, into STUDY/ship/
#   ship_check.sh CKPT   (REAL_ROOT: the real KITTI frame's folder, 3D-object layout)
set -euo pipefail
. /work/venv/bin/activate
ck=${1:?CKPT}
export REAL_ROOT=${REAL_ROOT:?the folder of the real KITTI frame in the 3D-object layout}
st=$(cd "$(dirname "$0")" && pwd); out=/work/runs/d200/ship
cd /work/main
rm -rf $out; mkdir -p $out $st/ship
undemon-export "$ck" --out $out/default --int8 --calib /work/data5/synth/2000_01_01 --calib-frames 64 \
  2>&1 | sed "s|$out|/work/runs/d200/ship|g" > $st/ship/export.txt
{ echo '$ undemon-eval depth --data /work/data4/heldout --split /work/data4/heldout/eval_frames.txt --model SHIP/default --gt-source png'
  undemon-eval depth --data /work/data4/heldout --split /work/data4/heldout/eval_frames.txt --model $out/default \
    --gt-source png --json $st/ship/depth_heldout_int8.json 2>&1; } > $st/ship/depth_heldout_int8.txt
python benchmarks/real_frame.py "$REAL_ROOT" 000008 --model $out/default --out $out/real_int8 > /dev/null 2>&1
cp $out/real_int8.txt $st/ship/real_int8.txt; cp $out/real_int8.json $st/ship/real_int8.json
tail -n 2 $st/ship/depth_heldout_int8.txt; sed -n 3p $st/ship/real_int8.txt
