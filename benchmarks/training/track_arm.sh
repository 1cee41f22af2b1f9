#!/usr/bin/env bash
# Score the checkpoints of RUNS/NAME at steps 1000-4000 and then every 2000 steps as they appear,
# into STUDY/track/NAME-STEP/ (the resolution study's score.sh, nice 5), until the run has ended.
#   Usage: track_arm.sh STUDY NAME RUNS   (REAL, DATA: as score.sh reads them)
set -uo pipefail
st=${1:?STUDY}; name=${2:?NAME}; runs=${3:?RUNS}
score="$(cd "$(dirname "$0")" && pwd)/study-2026-12-24-resolution/score.sh"
while :; do
  for ck in "$runs/$name"/step_*.pt; do
    [ -f "$ck" ] || continue
    step=$((10#$(basename "$ck" .pt | sed 's/step_//')))
    [ $((step % 1000)) -eq 0 ] && { [ "$step" -le 4000 ] || [ $((step % 2000)) -eq 0 ]; } || continue
    out="$st/track/$name-$(printf %05d "$step")"
    [ -f "$out/done" ] || REAL="$REAL" nice -n 5 "$score" "$ck" "$out" > /dev/null 2>&1
  done
  kill -0 "$(cat "$runs/$name.pid")" 2> /dev/null || break
  sleep 60
done
