#!/usr/bin/env bash
# The resolution study's l256 arm again on DATA: its 40 drives with the close ones rendered under
# train-tall (tall hedges), everything else as that arm: the same snippets, init, seed, options;
# one thread at nice 2, for BUDGET_MIN minutes (default 100).   Usage: launch.sh DATA RUNS
set -uo pipefail
data=${1:?DATA}; runs=${2:?RUNS}
st=$(cd "$(dirname "$0")" && pwd)
res="$st/../study-2026-12-24-resolution"
mkdir -p "$runs"
if [ -f "$runs/tall/last.pt" ]; then start=(--resume); else start=(--init models/default); fi
nice -n 2 undemon-train --data "$data" --stereo-only --config "$res/study.toml" --lr 5e-5 --batch-size 4 \
  --steps 20000 --time-budget "${BUDGET_MIN:-100}" --threads 1 --compile-loss --colour-augment wide \
  --log-every 50 --val-every 500 --checkpoint-every 250 --height 128 --width 256 \
  --out "$runs/tall" "${start[@]}" >> "$runs/tall.log" 2>&1 &
echo $! > "$runs/tall.pid"
echo "tall started $(date -u +%FT%TZ) pid $(cat "$runs/tall.pid")" >> "$st/events.txt"
wait
echo "tall ended $(date -u +%FT%TZ)" >> "$st/events.txt"
