#!/usr/bin/env bash
# after both arms stop: each final scored by the 200-drive study's score.sh, every 500-step checkpoint by the
# flip study's pair.sh, both finals by the yaw probe on the 12 seed-1 held-out drives
set -uo pipefail
. /work/venv/bin/activate
export REAL_ROOT=${REAL_ROOT:?the folder of the real KITTI frame in the 3D-object layout}
st=/work/main/benchmarks/training/study-2026-12-17-2105-flip-100
flip=$st/../study-2026-12-17-2025-flip-pp
r=/work/runs/flip100
for arm in c p; do while kill -0 $(cat $r/$arm.pid) 2> /dev/null; do sleep 10; done; done
sleep 5
mkdir -p $r/final $st/wide_check
for arm in c p; do
  cp $r/$arm/last.pt $r/final/$arm-final.pt
  bash $flip/../study-2026-12-17-1720-200drives/score.sh $r/final/$arm-final.pt $r/eval/$arm-final.eval
  bash $flip/pair.sh $arm $r/$arm $r/pair 500 1000 1500 2000
  python $flip/yaw_probe.py --model $r/eval/$arm-final.eval/model --data /work/data11/heldout-s1 \
    --drives 00,01,02,03,04,05,06,07,08,09,10,11 --json $st/wide_check/$arm-final.json > $st/wide_check/$arm-final.txt 2>&1
done
echo "finals and checkpoints evaluated $(date -u +%H:%M:%S)" >> $st/events.txt
