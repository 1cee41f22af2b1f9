#!/usr/bin/env bash
# both arms side by side, one thread each
set -uo pipefail
. /work/venv/bin/activate
st=/work/main/benchmarks/training/study-2026-12-17-2105-flip-100
r=/work/runs/flip100
cd /work/main
mkdir -p $r
for arm in c p; do
  extra=""; [ $arm = p ] && extra="--flip-about principal-point"
  nice -n 10 /work/gen-wt2-bin/undemon-train --data /work/data7/synth --init models/default \
    --config $st/study.toml --lr 5e-5 --threads 1 --compile-loss --log-every 50 --val-every 500 --checkpoint-every 500 \
    --colour-augment wide --batch-size 4 --steps 2000 --time-budget 70 $extra --out $r/$arm > $r/$arm.log 2>&1 &
  echo $! > $r/$arm.pid
done
echo "arms started $(date -u +%H:%M:%S)" >> $st/events.txt
wait
echo "arms ended $(date -u +%H:%M:%S)" >> $st/events.txt
