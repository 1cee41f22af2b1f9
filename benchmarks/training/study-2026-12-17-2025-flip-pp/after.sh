#!/usr/bin/env bash
# after the run stops: its final scored by the 200-drive study's score.sh, then both arms' paired checkpoints
set -uo pipefail
. /work/venv/bin/activate
export REAL_ROOT=${REAL_ROOT:?the folder of the real KITTI frame in the 3D-object layout}
st=/work/main/benchmarks/training/study-2026-12-17-2025-flip-pp
r=/work/runs/flip
while kill -0 $(cat $r/run.pid) 2> /dev/null; do sleep 10; done
sleep 5
mkdir -p $r/final
cp $r/run/last.pt $r/final/f-final.pt
bash $st/../study-2026-12-17-1720-200drives/score.sh $r/final/f-final.pt $r/eval/f-final.eval
echo "f-final evaluated $(date -u +%H:%M:%S)" >> $st/events.txt
bash $st/pair.sh g /work/runs/gentle/run $r/pair 500 1000 1500 2000 2500
bash $st/pair.sh f $r/run $r/pair 500 1000 1500 2000 2500 3000 3500 4000
echo "paired checkpoints evaluated $(date -u +%H:%M:%S)" >> $st/events.txt
