#!/usr/bin/env bash
# after both arms stop: the three candidates fixed in the study's README, evaluated (fp32)
# REAL_ROOT: the folder of the real KITTI frame in the 3D-object layout (image_2, velodyne, calib)
set -uo pipefail
while pgrep -f "s7/q200/run" > /dev/null || pgrep -f "s7/h200/run" > /dev/null; do sleep 10; done
sleep 30
cd /work/main
out=/work/runs/s7/final; mkdir -p $out
cp /work/runs/s7/q200/run/last.pt $out/q200-final.pt; cp /work/runs/s7/h200/run/last.pt $out/h200-final.pt
python -m undemon.train.average $out/soup200.pt $out/q200-final.pt /work/runs/s7/q-final.pt > $out/soup200.txt 2>&1
ev() { benchmarks/training_study_eval.sh $out/$1.pt $out/$1.eval /work/data4 "$REAL_ROOT" 000008 > $out/$1.evallog 2>&1; }
ev q200-final & ev h200-final & wait
ev soup200
for a in q200-final h200-final soup200; do
  python benchmarks/pose_generalisation.py --model $out/$a.eval/model --set unseen=/work/data5/synth:24,25 \
    --set heldout=/work/data4/heldout:00,01,02 --out $out/$a.eval/pose_generalisation.json \
    > $out/$a.eval/pose_generalisation.txt 2>&1
done
date > $out/done
