#!/usr/bin/env bash
# The resolution study's l256 arm again with each far pixel's disparity gradient raised
# (--far-gradient-gain 8), everything else as that arm: the same drives, init, seed, options; one
# thread at nice 2, for BUDGET_MIN minutes (default 135).   Usage: launch.sh DATA RUNS
set -uo pipefail
data=${1:?DATA}; runs=${2:?RUNS}
st=$(cd "$(dirname "$0")" && pwd)
res="$st/../study-2026-12-24-resolution"
mkdir -p "$runs"
if [ -f "$runs/fg8/last.pt" ]; then start=(--resume); else start=(--init models/default); fi
nice -n 2 undemon-train --data "$data" --stereo-only --config "$res/study.toml" --lr 5e-5 --batch-size 4 \
  --steps 20000 --time-budget "${BUDGET_MIN:-135}" --threads 1 --compile-loss --colour-augment wide \
  --log-every 50 --val-every 500 --checkpoint-every 250 --height 128 --width 256 --far-gradient-gain 8 \
  --out "$runs/fg8" "${start[@]}" >> "$runs/fg8.log" 2>&1 &
echo $! > "$runs/fg8.pid"
echo "fg8 started $(date -u +%FT%TZ) pid $(cat "$runs/fg8.pid")" >> "$st/events.txt"
wait
echo "fg8 ended $(date -u +%FT%TZ)" >> "$st/events.txt"
