#!/usr/bin/env bash
# both arms side by side, one thread each: the PoseNet alone (--freeze-disp) from the bundled model
set -uo pipefail
. /work/venv/bin/activate
st=/work/main/benchmarks/training/study-2026-12-17-2320-pose-only
r=/work/runs/poseonly
cd /work/main
mkdir -p $r
for arm in c p; do
  extra=""; [ $arm = p ] && extra="--flip-about principal-point"
  nice -n 10 /work/gen-wt3-bin/undemon-train --data /work/data10/synth --init models/default --freeze-disp \
    --config $st/study.toml --lr 5e-5 --threads 1 --compile-loss --log-every 50 --val-every 9000 --checkpoint-every 500 \
    --colour-augment wide --batch-size 4 --steps 9000 --time-budget 100 $extra --out $r/$arm > $r/$arm.log 2>&1 &
  echo $! > $r/$arm.pid
done
echo "arms started $(date -u +%H:%M:%S)" >> $st/events.txt
wait
echo "arms ended $(date -u +%H:%M:%S)" >> $st/events.txt
