#!/usr/bin/env bash
# the gentle run's command with --flip-about principal-point; no tracking beside it
set -uo pipefail
. /work/venv/bin/activate
st=/work/main/benchmarks/training/study-2026-12-17-2025-flip-pp
r=/work/runs/flip
cd /work/main
mkdir -p $r
nice -n 10 /work/gen-wt2-bin/undemon-train --data /work/data10/synth --init models/default \
  --config $st/study.toml --lr 5e-5 --threads 2 --compile-loss --log-every 50 --val-every 500 --checkpoint-every 500 \
  --colour-augment wide --batch-size 4 --steps 4000 --time-budget 60 --flip-about principal-point \
  --out $r/run > $r/run.log 2>&1 &
echo $! > $r/run.pid
echo "run started $(date -u +%H:%M:%S)" >> $st/events.txt
wait
echo "run ended $(date -u +%H:%M:%S)" >> $st/events.txt
