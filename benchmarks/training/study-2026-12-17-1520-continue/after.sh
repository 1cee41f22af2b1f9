#!/usr/bin/env bash
# after the run stops: its final evaluated as the resume study's after.sh did (fp32; held-out, heldout-wide,
# heldout-close, real frame, pose step lines, samples/sequence), then every 1000-step checkpoint tracked. Outputs under
# /work/runs/cont; their text and JSON files are copied beside this script. REAL_ROOT: the real KITTI frame's folder
# (3D-object layout)
set -uo pipefail
. /work/venv/bin/activate
export REAL_ROOT=${REAL_ROOT:?the folder of the real KITTI frame in the 3D-object layout}
st=/work/main/benchmarks/training/study-2026-12-17-1520-continue
while kill -0 $(cat /work/runs/cont/run.pid) 2> /dev/null; do sleep 10; done
sleep 5
cd /work/main
run=/work/runs/cont/run; out=/work/runs/cont/final; mkdir -p $out
cp $run/last.pt $out/c2-final.pt
for cand in c2-final; do  # one candidate
  ev=/work/runs/cont/eval/$cand.eval
  benchmarks/training_study_eval.sh $out/$cand.pt $ev /work/data4 "$REAL_ROOT" 000008 > $out/$cand.evallog 2>&1
  python benchmarks/pose_generalisation.py --model $ev/model --set unseen=/work/data5/synth:24,25 \
    --set heldout=/work/data4/heldout:00,01,02 --out $ev/pose_generalisation.json > $ev/pose_generalisation.txt 2>&1
  bash $st/../study-2026-12-17-1130-close/close_eval.sh $ev/model /work/runs/cont/eval/$cand.close > /dev/null 2>&1
  { echo '$ undemon-eval pose --gt samples/sequence/poses_gt.txt --seq-dir samples/sequence --snippet 3 --model MODEL   (progress lines left out)'
    undemon-eval pose --gt samples/sequence/poses_gt.txt --seq-dir samples/sequence --snippet 3 --model $ev/model 2>&1 \
      | grep -v "^odometry: [0-9]*/"; } > $ev/pose_samples_sequence.txt
  echo "$cand evaluated $(date -u +%H:%M:%S)" >> $st/events.txt
done
bash $st/../study-2026-12-17-0830-sharpness/track.sh c2 $run /work/runs/cont/track
echo "checkpoints tracked $(date -u +%H:%M:%S)" >> $st/events.txt
date > $out/done
