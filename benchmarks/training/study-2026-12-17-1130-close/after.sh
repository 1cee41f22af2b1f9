#!/usr/bin/env bash
# after k-wide stops: its final evaluated (fp32: held-out, heldout-wide, real frame, pose step lines, heldout-close,
# samples/sequence), then every 1000-step checkpoint tracked. Outputs under /work/runs/close (eval/, track/); their
# text and JSON files are copied beside this script. REAL_ROOT: the real KITTI frame's folder (3D-object layout)
set -uo pipefail
. /work/venv/bin/activate
export REAL_ROOT=${REAL_ROOT:?the folder of the real KITTI frame in the 3D-object layout}
st=/work/main/benchmarks/training/study-2026-12-17-1130-close
while kill -0 $(cat /work/runs/close/k-wide.pid) 2> /dev/null; do sleep 10; done
sleep 5
cd /work/main
out=/work/runs/close/final; ev=/work/runs/close/eval/k-wide.eval; mkdir -p $out
cp /work/runs/close/k-wide/run/last.pt $out/k-wide-final.pt
benchmarks/training_study_eval.sh $out/k-wide-final.pt $ev /work/data4 "$REAL_ROOT" 000008 > $out/k-wide.evallog 2>&1
python benchmarks/pose_generalisation.py --model $ev/model --set unseen=/work/data5/synth:24,25 \
  --set heldout=/work/data4/heldout:00,01,02 --out $ev/pose_generalisation.json > $ev/pose_generalisation.txt 2>&1
bash $st/close_eval.sh $ev/model /work/runs/close/eval/k-wide.close > /dev/null 2>&1
{ echo '$ undemon-eval pose --gt samples/sequence/poses_gt.txt --seq-dir samples/sequence --snippet 3 --model MODEL   (progress lines left out)'
  undemon-eval pose --gt samples/sequence/poses_gt.txt --seq-dir samples/sequence --snippet 3 --model $ev/model 2>&1 \
    | grep -v "^odometry: [0-9]*/"; } > $ev/pose_samples_sequence.txt
echo "final evaluated $(date -u +%H:%M:%S)" >> $st/events.txt
bash $st/../study-2026-12-17-0830-sharpness/track.sh k-wide /work/runs/close/k-wide/run /work/runs/close/track
echo "checkpoints tracked $(date -u +%H:%M:%S)" >> $st/events.txt
date > $out/done
