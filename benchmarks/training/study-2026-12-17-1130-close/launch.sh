#!/usr/bin/env bash
# wait for the data (make_data.sh), then start the arm; track.sh (the sharpness study's) every 2 minutes beside it
set -uo pipefail
. /work/venv/bin/activate
st=/work/main/benchmarks/training/study-2026-12-17-1130-close
export REAL_ROOT=${REAL_ROOT:?the folder of the real KITTI frame in the 3D-object layout}
while ! grep -q "data done" /work/runs/close/make_data.log; do
  pgrep -f make_data.sh > /dev/null || { echo "data script ended without finishing" >> $st/events.txt; exit 1; }
  sleep 10
done
echo "data ready $(date -u +%H:%M:%S)" >> $st/events.txt
cd /work/main
nice -n 5 /work/gen-wt-bin/undemon-train --data /work/data7/synth --init models/default --config $st/study.toml --lr 1e-4 \
  --threads 2 --compile-loss --log-every 50 --val-every 500 --checkpoint-every 500 --colour-augment wide --batch-size 4 \
  --steps 10000 --time-budget 90 --out /work/runs/close/k-wide/run > /work/runs/close/k-wide.log 2>&1 &
echo $! > /work/runs/close/k-wide.pid
echo "k-wide started $(date -u +%H:%M:%S)" >> $st/events.txt
sleep 60
while kill -0 $(cat /work/runs/close/k-wide.pid) 2> /dev/null; do
  OMP_NUM_THREADS=1 bash $st/../study-2026-12-17-0830-sharpness/track.sh k-wide /work/runs/close/k-wide/run /work/runs/close/track
  sleep 120
done
echo "k-wide ended $(date -u +%H:%M:%S)" >> $st/events.txt
