#!/usr/bin/env bash
# the second schedule from k-wide's final; track.sh (the sharpness study's) every 2 minutes beside it
set -uo pipefail
. /work/venv/bin/activate
st=/work/main/benchmarks/training/study-2026-12-17-1520-continue
export REAL_ROOT=${REAL_ROOT:?the folder of the real KITTI frame in the 3D-object layout}
cd /work/main
nice -n 5 /work/gen-wt-bin/undemon-train --data /work/data7/synth --init /work/runs/resume/final/k10000.pt \
  --config $st/study.toml --lr 1e-4 --threads 2 --compile-loss --log-every 50 --val-every 500 --checkpoint-every 500 \
  --colour-augment wide --batch-size 4 --steps 5500 --time-budget 85 --out /work/runs/cont/run > /work/runs/cont/run.log 2>&1 &
echo $! > /work/runs/cont/run.pid
echo "run started $(date -u +%H:%M:%S)" >> $st/events.txt
sleep 60
while kill -0 $(cat /work/runs/cont/run.pid) 2> /dev/null; do
  OMP_NUM_THREADS=1 bash $st/../study-2026-12-17-0830-sharpness/track.sh c2 /work/runs/cont/run /work/runs/cont/track
  sleep 120
done
echo "run ended $(date -u +%H:%M:%S)" >> $st/events.txt
