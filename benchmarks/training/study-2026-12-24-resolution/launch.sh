#!/usr/bin/env bash
# Both arms of the resolution study at once, one thread each at nice 10, on the same rendered drives
# (256x512 frames; the 128x256 arm's loader resizes them), the same recipe and the same wall clock.
# Usage: launch.sh DATA RUNS   (DATA: undemon-synth --layout raw output; RUNS: a folder for the runs)
set -uo pipefail
data=$1; runs=$2
st=$(cd "$(dirname "$0")" && pwd)
mkdir -p "$runs"
common=(--data "$data" --stereo-only --config "$st/study.toml" --lr 5e-5 --batch-size 4
        --steps 20000 --time-budget "${BUDGET_MIN:-95}" --threads 1 --compile-loss --colour-augment wide
        --log-every 50 --val-every 500 --checkpoint-every 250)
for arm in h512:256:512 l256:128:256; do
  IFS=: read -r name h w <<< "$arm"
  if [ -f "$runs/$name/last.pt" ]; then start=(--resume); else start=(--init models/default); fi
  nice -n 10 undemon-train "${common[@]}" --height "$h" --width "$w" --out "$runs/$name" "${start[@]}" \
    >> "$runs/$name.log" 2>&1 &
  echo $! > "$runs/$name.pid"
  echo "$name started $(date -u +%FT%TZ) pid $(cat "$runs/$name.pid")" >> "$st/events.txt"
done
wait
echo "both arms ended $(date -u +%FT%TZ)" >> "$st/events.txt"
