#!/usr/bin/env bash
# after both arms stop: each arm's final and its mean of steps 6500, 7000, 7500 scored in full (one run and both
# test-time flags)
set -uo pipefail
. /work/venv/bin/activate
st=/work/main/benchmarks/training/study-2026-12-18-0205-mirror-consistency
score=/work/main/benchmarks/training/study-2026-12-17-2320-pose-only/score_pose.sh
r=/work/runs/mirror
for arm in c0 m05; do while kill -0 $(cat $r/$arm.pid) 2> /dev/null; do sleep 10; done; done
sleep 5
mkdir -p $r/final
for arm in c0 m05; do
  cp $r/$arm/last.pt $r/final/$arm-final.pt
  python -m undemon.train.average $r/final/$arm-mean.pt $r/$arm/step_0006500.pt $r/$arm/step_0007000.pt \
    $r/$arm/step_0007500.pt > $r/final/$arm-mean.average.txt 2>&1
  for cand in final mean; do bash $score $r/final/$arm-$cand.pt $r/eval/$arm-$cand; done
done
echo "finals and means scored $(date -u +%H:%M:%S)" >> $st/events.txt
