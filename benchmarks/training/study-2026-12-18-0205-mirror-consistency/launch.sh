#!/usr/bin/env bash
# both arms side by side, one thread each: the PoseNet alone (--freeze-disp) from the bundled model, without
# (c0) and with (m05) the mirror-consistency term
set -uo pipefail
. /work/venv/bin/activate
st=/work/main/benchmarks/training/study-2026-12-18-0205-mirror-consistency
r=/work/runs/mirror
cd /work/main
mkdir -p $r
for arm in c0 m05; do
  w=0; [ $arm = m05 ] && w=0.5
  nice -n 10 /work/gen-wt4-bin/undemon-train --data /work/data10/synth --init models/default --freeze-disp \
    --config $st/study.toml --lr 5e-5 --threads 1 --compile-loss --log-every 50 --val-every 7500 --checkpoint-every 500 \
    --colour-augment wide --batch-size 4 --steps 7500 --time-budget 120 --mirror-consistency $w --out $r/$arm > $r/$arm.log 2>&1 &
  echo $! > $r/$arm.pid
done
echo "arms started $(date -u +%H:%M:%S)" >> $st/events.txt
wait
echo "arms ended $(date -u +%H:%M:%S)" >> $st/events.txt
