#!/usr/bin/env bash
# the gentle run: the bundled model on the 200 drives at half the learning rate, 4000 steps; no tracking beside it
# (after.sh tracks the 1000-step checkpoints once it stops)
set -uo pipefail
. /work/venv/bin/activate
st=/work/main/benchmarks/training/study-2026-12-17-1845-gentle
r=/work/runs/gentle
cd /work/main
mkdir -p $r
nice -n 10 /work/gen-wt-bin/undemon-train --data /work/data10/synth --init models/default \
  --config $st/study.toml --lr 5e-5 --threads 2 --compile-loss --log-every 50 --val-every 500 --checkpoint-every 500 \
  --colour-augment wide --batch-size 4 --steps 4000 --time-budget 50 --out $r/run > $r/run.log 2>&1 &
echo $! > $r/run.pid
echo "run started $(date -u +%H:%M:%S)" >> $st/events.txt
wait
echo "run ended $(date -u +%H:%M:%S)" >> $st/events.txt
