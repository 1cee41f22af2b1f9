#!/usr/bin/env bash
# while the arms run: each arm's 1000-step checkpoints scored as they appear (one run only), into RUN/track/
set -uo pipefail
. /work/venv/bin/activate
st=/work/main/benchmarks/training/study-2026-12-17-2320-pose-only
r=/work/runs/poseonly
while :; do
  alive=0
  for arm in c p; do kill -0 $(cat $r/$arm.pid) 2> /dev/null && alive=1; done
  for step in 1000 2000 3000 4000 5000 6000 7000 8000; do
    for arm in c p; do
      ck=$(printf "%s/%s/step_%07d.pt" $r $arm $step)
      [ -f "$ck" ] && VARIANTS=one bash $st/score_pose.sh "$ck" $r/track/$arm-$step
    done
  done
  [ $alive = 1 ] || break
  sleep 60
done
echo "tracking ended $(date -u +%H:%M:%S)" >> $st/events.txt
