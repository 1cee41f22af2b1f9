#!/usr/bin/env bash
# after the resumed k-wide stops: candidate (a), its final, and candidate (b), the tail mean of its checkpoints at
# 8000, 9000 and 10000, evaluated as the close study's after.sh and tail_mean.sh did (fp32; held-out, heldout-wide,
# heldout-close, real frame, pose step lines, samples/sequence), then the checkpoints 8000-10000 tracked.
# Outputs under /work/runs/resume; their text and JSON files are copied beside this script. REAL_ROOT: the real
# KITTI frame's folder (3D-object layout)
set -uo pipefail
. /work/venv/bin/activate
export REAL_ROOT=${REAL_ROOT:?the folder of the real KITTI frame in the 3D-object layout}
st=/work/main/benchmarks/training/study-2026-12-17-1420-resume
while kill -0 $(cat /work/runs/close/k-wide-resume.pid) 2> /dev/null; do sleep 10; done
sleep 5
cd /work/main
run=/work/runs/close/k-wide/run; out=/work/runs/resume/final; mkdir -p $out
cp $run/last.pt $out/k10000.pt
python -m undemon.train.average $out/k-tail10.pt $run/step_0008000.pt $run/step_0009000.pt $out/k10000.pt \
  > $out/k-tail10.average.txt 2>&1
for cand in k10000 k-tail10; do
  ev=/work/runs/resume/eval/$cand.eval
  benchmarks/training_study_eval.sh $out/$cand.pt $ev /work/data4 "$REAL_ROOT" 000008 > $out/$cand.evallog 2>&1
  python benchmarks/pose_generalisation.py --model $ev/model --set unseen=/work/data5/synth:24,25 \
    --set heldout=/work/data4/heldout:00,01,02 --out $ev/pose_generalisation.json > $ev/pose_generalisation.txt 2>&1
  bash $st/../study-2026-12-17-1130-close/close_eval.sh $ev/model /work/runs/resume/eval/$cand.close > /dev/null 2>&1
  { echo '$ undemon-eval pose --gt samples/sequence/poses_gt.txt --seq-dir samples/sequence --snippet 3 --model MODEL   (progress lines left out)'
    undemon-eval pose --gt samples/sequence/poses_gt.txt --seq-dir samples/sequence --snippet 3 --model $ev/model 2>&1 \
      | grep -v "^odometry: [0-9]*/"; } > $ev/pose_samples_sequence.txt
  echo "$cand evaluated $(date -u +%H:%M:%S)" >> $st/events.txt
done
bash $st/../study-2026-12-17-0830-sharpness/track.sh k-wide $run /work/runs/close/track
echo "checkpoints tracked $(date -u +%H:%M:%S)" >> $st/events.txt
date > $out/done
