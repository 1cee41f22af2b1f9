#!/usr/bin/env bash
# while the arms run: each arm's 1000-step checkpoints scored as they appear (one run only), into RUN/track/
set -uo pipefail
. /work/venv/bin/activate
st=/work/main/benchmarks/training/study-2026-12-18-0205-mirror-consistency
score=/work/main/benchmarks/training/study-2026-12-17-2320-pose-only/score_pose.sh
r=/work/runs/mirror
while :; do
  alive=0
  for arm in c0 m05; do kill -0 $(cat $r/$arm.pid) 2> /dev/null && alive=1; done
  for step in 1000 2000 3000 4000 5000 6000 7000; do
    for arm in c0 m05; do
      ck=$(printf "%s/%s/step_%07d.pt" $r $arm $step)
      [ -f "$ck" ] && VARIANTS=one bash $score "$ck" $r/track/$arm-$step
    done
  done
  [ $alive = 1 ] || break
  sleep 60
done
echo "tracking ended $(date -u +%H:%M:%S)" >> $st/events.txt
