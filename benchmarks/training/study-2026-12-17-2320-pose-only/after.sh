#!/usr/bin/env bash
# after both arms stop: each arm's final and its mean of steps 8000, 8500, 9000 scored in full (one run and both
# test-time flags)
set -uo pipefail
. /work/venv/bin/activate
st=/work/main/benchmarks/training/study-2026-12-17-2320-pose-only
r=/work/runs/poseonly
for arm in c p; do while kill -0 $(cat $r/$arm.pid) 2> /dev/null; do sleep 10; done; done
sleep 5
mkdir -p $r/final
for arm in c p; do
  cp $r/$arm/last.pt $r/final/$arm-final.pt
  python -m undemon.train.average $r/final/$arm-mean.pt $r/$arm/step_0008000.pt $r/$arm/step_0008500.pt \
    $r/$arm/step_0009000.pt > $r/final/$arm-mean.average.txt 2>&1
  for cand in final mean; do bash $st/score_pose.sh $r/final/$arm-$cand.pt $r/eval/$arm-$cand; done
done
echo "finals and means scored $(date -u +%H:%M:%S)" >> $st/events.txt
