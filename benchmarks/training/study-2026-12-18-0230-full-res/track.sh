#!/usr/bin/env bash
# while the run goes: every 1000-step checkpoint scored as it appears (depth_score.sh), then the last checkpoint
set -uo pipefail
. /work/venv/bin/activate
st=/work/main/benchmarks/training/study-2026-12-18-0230-full-res
r=/work/runs/fullres
export REAL_ROOT=${REAL_ROOT:?the folder of the real KITTI frame in the 3D-object layout}
while [ ! -f $r/f.pid ]; do sleep 20; done
while :; do
  alive=0; kill -0 $(cat $r/f.pid) 2> /dev/null && alive=1
  for step in 1000 2000 3000; do
    ck=$(printf "%s/f/step_%07d.pt" $r $step)
    [ -f "$ck" ] && bash $st/depth_score.sh "$ck" $r/track/f-$step
  done
  [ $alive = 1 ] || break
  sleep 60
done
sleep 5
mkdir -p $r/final && cp $r/f/last.pt $r/final/f-final.pt && bash $st/depth_score.sh $r/final/f-final.pt $r/eval/f-final
echo "tracking and the final scored $(date -u +%H:%M:%S)" >> $st/events.txt
