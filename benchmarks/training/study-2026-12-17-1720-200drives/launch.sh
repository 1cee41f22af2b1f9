#!/usr/bin/env bash
# the run from the bundled model on 200 drives; track.sh (the sharpness study's) every 2 minutes beside it
set -uo pipefail
. /work/venv/bin/activate
st=/work/main/benchmarks/training/study-2026-12-17-1720-200drives
r=/work/runs/d200
export REAL_ROOT=${REAL_ROOT:?the folder of the real KITTI frame in the 3D-object layout}
cd /work/main
mkdir -p $r
nice -n 5 /work/gen-wt-bin/undemon-train --data /work/data10/synth --init models/default \
  --config $st/study.toml --lr 1e-4 --threads 2 --compile-loss --log-every 50 --val-every 500 --checkpoint-every 500 \
  --colour-augment wide --batch-size 4 --steps 8000 --time-budget 110 --out $r/run > $r/run.log 2>&1 &
echo $! > $r/run.pid
echo "run started $(date -u +%H:%M:%S)" >> $st/events.txt
sleep 60
while kill -0 $(cat $r/run.pid) 2> /dev/null; do
  OMP_NUM_THREADS=1 bash $st/../study-2026-12-17-0830-sharpness/track.sh d200 $r/run $r/track
  sleep 120
done
echo "run ended $(date -u +%H:%M:%S)" >> $st/events.txt
