#!/usr/bin/env bash
# after s-wide stops (c-wide was stopped early: README.txt, change of plan): its final evaluated (fp32), then every
# 1000-step checkpoint tracked
# Outputs under /work/runs/s8 (eval/, track/); their text and JSON files are copied beside this script.
# REAL_ROOT: the folder of the real KITTI frame in the 3D-object layout (image_2, velodyne, calib)
set -uo pipefail
. /work/venv/bin/activate
st=/work/main/benchmarks/training/study-2026-12-17-0830-sharpness
while pgrep -f "s8/s-wide/run" > /dev/null; do sleep 10; done  # (rerun by hand after the fix: the venv line was missing)
sleep 20
cd /work/main
out=/work/runs/s8/final; mkdir -p $out
cp /work/runs/s8/s-wide/run/last.pt $out/s-wide-final.pt
ev() { benchmarks/training_study_eval.sh $out/$1.pt /work/runs/s8/eval/$1.eval /work/data4 "$REAL_ROOT" 000008 > $out/$1.evallog 2>&1
  python benchmarks/pose_generalisation.py --model /work/runs/s8/eval/$1.eval/model --set unseen=/work/data5/synth:24,25 \
    --set heldout=/work/data4/heldout:00,01,02 --out /work/runs/s8/eval/$1.eval/pose_generalisation.json \
    > /work/runs/s8/eval/$1.eval/pose_generalisation.txt 2>&1; }
ev s-wide-final
echo "finals evaluated $(date -u +%H:%M:%S)" >> $st/events.txt
bash $st/track.sh s-wide /work/runs/s8/s-wide/run /work/runs/s8/track
echo "checkpoints tracked $(date -u +%H:%M:%S)" >> $st/events.txt
date > $out/done
