#!/usr/bin/env bash
# Score the run's checkpoint every EVERY steps (default 4000) as it appears, into track/mix-STEP/
# (the resolution study's score.sh), until the run has ended.   track.sh RUNS
set -uo pipefail
runs=${1:?RUNS}; every=${EVERY:-4000}
st=$(cd "$(dirname "$0")" && pwd)
score=$st/../study-2026-12-24-resolution/score.sh
while :; do
  for ck in "$runs/mix"/step_*.pt; do
    [ -f "$ck" ] || continue
    step=$((10#$(basename "$ck" .pt | sed 's/step_//')))
    [ $((step % every)) -eq 0 ] || continue
    out="$st/track/mix-$(printf %05d "$step")"
    [ -f "$out/done" ] || REAL="$REAL" nice -n 5 "$score" "$ck" "$out" > /dev/null 2>&1
  done
  kill -0 "$(cat "$runs/mix.pid")" 2> /dev/null || break
  sleep 60
done
