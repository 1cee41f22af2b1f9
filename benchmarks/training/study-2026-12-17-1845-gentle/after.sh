#!/usr/bin/env bash
# after the run stops: its final scored by the 200-drive study's score.sh, then its 1000-step checkpoints tracked
set -uo pipefail
. /work/venv/bin/activate
export REAL_ROOT=${REAL_ROOT:?the folder of the real KITTI frame in the 3D-object layout}
st=/work/main/benchmarks/training/study-2026-12-17-1845-gentle
r=/work/runs/gentle
sleep 5
while kill -0 $(cat $r/run.pid) 2> /dev/null; do sleep 10; done
sleep 5
mkdir -p $r/final
cp $r/run/last.pt $r/final/g-final.pt
bash $st/../study-2026-12-17-1720-200drives/score.sh $r/final/g-final.pt $r/eval/g-final.eval
echo "g-final evaluated $(date -u +%H:%M:%S)" >> $st/events.txt
bash $st/../study-2026-12-17-0830-sharpness/track.sh g $r/run $r/track
echo "checkpoints tracked $(date -u +%H:%M:%S)" >> $st/events.txt
