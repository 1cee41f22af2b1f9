#!/usr/bin/env bash
# Score the run's checkpoints at steps 1000-4000 and then every 2000 steps as they appear, into
# track/tall-STEP/ (the resolution study's score.sh, nice 5), until the run has ended.   track.sh RUNS
set -uo pipefail
runs=${1:?RUNS}
st=$(cd "$(dirname "$0")" && pwd)
score="$st/../study-2026-12-24-resolution/score.sh"
while :; do
  for ck in "$runs/tall"/step_*.pt; do
    [ -f "$ck" ] || continue
    step=$((10#$(basename "$ck" .pt | sed 's/step_//')))
    [ $((step % 1000)) -eq 0 ] && { [ "$step" -le 4000 ] || [ $((step % 2000)) -eq 0 ]; } || continue
    out="$st/track/tall-$(printf %05d "$step")"
    [ -f "$out/done" ] || REAL="$REAL" nice -n 5 "$score" "$ck" "$out" > /dev/null 2>&1
  done
  kill -0 "$(cat "$runs/tall.pid")" 2> /dev/null || break
  sleep 60
done
