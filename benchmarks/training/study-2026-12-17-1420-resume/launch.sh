#!/usr/bin/env bash
# resume k-wide to the end of its schedule; track.sh (the sharpness study's) every 2 minutes beside it
set -uo pipefail
. /work/venv/bin/activate
st=/work/main/benchmarks/training/study-2026-12-17-1420-resume
export REAL_ROOT=${REAL_ROOT:?the folder of the real KITTI frame in the 3D-object layout}
cd /work/main
nice -n 5 /work/gen-wt-bin/undemon-train --data /work/data7/synth --out /work/runs/close/k-wide/run --resume --threads 2 --compile-loss \
  --time-budget 60 > /work/runs/close/k-wide-resume.log 2>&1 &
echo $! > /work/runs/close/k-wide-resume.pid
echo "k-wide resumed $(date -u +%H:%M:%S)" >> $st/events.txt
sleep 60
while kill -0 $(cat /work/runs/close/k-wide-resume.pid) 2> /dev/null; do
  OMP_NUM_THREADS=1 bash $st/../study-2026-12-17-0830-sharpness/track.sh k-wide /work/runs/close/k-wide/run /work/runs/close/track
  sleep 120
done
echo "k-wide ended $(date -u +%H:%M:%S)" >> $st/events.txt
