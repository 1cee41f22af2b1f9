#!/usr/bin/env bash
# the third candidate: the mean of k-wide's 1000-step checkpoints from step 5000 on and its final, evaluated as the final
# is (fp32), after after.sh has finished. REAL_ROOT: the real KITTI frame's folder (3D-object layout)
set -uo pipefail
. /work/venv/bin/activate
export REAL_ROOT=${REAL_ROOT:?the folder of the real KITTI frame in the 3D-object layout}
st=/work/main/benchmarks/training/study-2026-12-17-1130-close
while [ ! -f /work/runs/close/final/done ]; do sleep 10; done
cd /work/main
run=/work/runs/close/k-wide/run; out=/work/runs/close/final; ev=/work/runs/close/eval/k-tail.eval
cks=(); for s in 5000 6000 7000 8000 9000; do [ -f $run/step_000$s.pt ] && cks+=($run/step_000$s.pt); done
python -m undemon.train.average $out/k-tail.pt "${cks[@]}" $out/k-wide-final.pt > $out/k-tail.average.txt 2>&1
benchmarks/training_study_eval.sh $out/k-tail.pt $ev /work/data4 "$REAL_ROOT" 000008 > $out/k-tail.evallog 2>&1
python benchmarks/pose_generalisation.py --model $ev/model --set unseen=/work/data5/synth:24,25 \
  --set heldout=/work/data4/heldout:00,01,02 --out $ev/pose_generalisation.json > $ev/pose_generalisation.txt 2>&1
bash $st/close_eval.sh $ev/model /work/runs/close/eval/k-tail.close > /dev/null 2>&1
echo "tail mean evaluated $(date -u +%H:%M:%S)" >> $st/events.txt
date > $out/tail_done
