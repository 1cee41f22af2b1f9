#!/usr/bin/env bash
# after the run stops: its final scored by score.sh, then every 1000-step checkpoint tracked; outputs under
# /work/runs/d200, their text and JSON files copied beside this script afterwards
set -uo pipefail
. /work/venv/bin/activate
export REAL_ROOT=${REAL_ROOT:?the folder of the real KITTI frame in the 3D-object layout}
st=/work/main/benchmarks/training/study-2026-12-17-1720-200drives
r=/work/runs/d200
while kill -0 $(cat $r/run.pid) 2> /dev/null; do sleep 10; done
sleep 5
mkdir -p $r/final
cp $r/run/last.pt $r/final/d200-final.pt
bash $st/score.sh $r/final/d200-final.pt $r/eval/d200-final.eval
echo "d200-final evaluated $(date -u +%H:%M:%S)" >> $st/events.txt
bash $st/../study-2026-12-17-0830-sharpness/track.sh d200 $r/run $r/track
echo "checkpoints tracked $(date -u +%H:%M:%S)" >> $st/events.txt
date > $r/final/done
