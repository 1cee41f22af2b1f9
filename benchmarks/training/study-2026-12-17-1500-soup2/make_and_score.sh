#!/usr/bin/env bash
# one candidate: the plain mean of the given checkpoints, scored in fp32 as the other studies' finals are
# (benchmarks/training_study_eval.sh: held-out, heldout-wide, real frame, pose; then heldout-close)
#   make_and_score.sh NAME CKPT...   (REAL_ROOT: the real KITTI frame's folder, 3D-object layout)
set -euo pipefail
. /work/venv/bin/activate
name=$1; shift
st=/work/main/benchmarks/training/study-2026-12-17-1500-soup2
out=/work/runs/soup2; ev=$out/$name.eval
cd /work/main
python -m undemon.train.average $out/$name.pt "$@" > $out/$name.average.txt 2>&1
benchmarks/training_study_eval.sh $out/$name.pt $ev /work/data4 "${REAL_ROOT:?}" 000008 > $out/$name.evallog 2>&1
bash $st/../study-2026-12-17-1130-close/close_eval.sh $ev/model $ev > /dev/null 2>&1
echo "$name scored $(date -u +%H:%M:%S)" >> $st/events.txt
