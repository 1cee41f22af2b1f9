#!/usr/bin/env bash
# Score each arm's checkpoint every EVERY steps (default 1000) as it appears, into track/ARM-STEP/
# (score.sh), until both arms have ended.   track.sh RUNS
set -uo pipefail
runs=${1:?RUNS}; every=${EVERY:-1000}
st=$(cd "$(dirname "$0")" && pwd)
while :; do
  for arm in h512 l256; do
    for ck in "$runs/$arm"/step_*.pt; do
      [ -f "$ck" ] || continue
      step=$((10#$(basename "$ck" .pt | sed 's/step_//')))
      [ $((step % every)) -eq 0 ] || continue
      out="$st/track/$arm-$(printf %05d "$step")"
      [ -f "$out/done" ] || REAL="$REAL" "$st/score.sh" "$ck" "$out" > /dev/null 2>&1
    done
  done
  kill -0 "$(cat "$runs/h512.pid")" 2> /dev/null || kill -0 "$(cat "$runs/l256.pid")" 2> /dev/null || break
  sleep 60
done
