#!/usr/bin/env bash
# the DispNet alone (--stereo-only) from the bundled model with the full-resolution loss, one thread, started
# when the control arm of the mirror-consistency study has ended and its core is free
set -uo pipefail
. /work/venv/bin/activate
st=/work/main/benchmarks/training/study-2026-12-18-0230-full-res
r=/work/runs/fullres
cd /work/main
mkdir -p $r
while kill -0 $(cat /work/runs/mirror/c0.pid) 2> /dev/null; do sleep 20; done
nice -n 10 /work/gen-wt4-bin/undemon-train --data /work/data10/synth --init models/default --stereo-only --full-res-loss \
  --config $st/study.toml --lr 5e-5 --threads 1 --compile-loss --log-every 50 --val-every 1000 --checkpoint-every 500 \
  --colour-augment wide --batch-size 4 --steps 3500 --time-budget 55 --out $r/f > $r/f.log 2>&1 &
echo $! > $r/f.pid
echo "f started $(date -u +%H:%M:%S)" >> $st/events.txt
wait
echo "f ended $(date -u +%H:%M:%S)" >> $st/events.txt
