#!/usr/bin/env bash
# The resolution study's l256 arm again with the loss on the DispNet's two finest scales only
# (--loss-scales 2), everything else as that arm: the same drives, init, seed, options; one thread
# at nice 2, for BUDGET_MIN minutes (default 45).   Usage: launch.sh DATA RUNS
set -uo pipefail
data=${1:?DATA}; runs=${2:?RUNS}
st=$(cd "$(dirname "$0")" && pwd)
res="$st/../study-2026-12-24-resolution"
mkdir -p "$runs"
if [ -f "$runs/ls2/last.pt" ]; then start=(--resume); else start=(--init models/default); fi
nice -n 2 undemon-train --data "$data" --stereo-only --config "$res/study.toml" --lr 5e-5 --batch-size 4 \
  --steps 20000 --time-budget "${BUDGET_MIN:-45}" --threads 1 --compile-loss --colour-augment wide \
  --log-every 50 --val-every 500 --checkpoint-every 250 --height 128 --width 256 --loss-scales 2 \
  --out "$runs/ls2" "${start[@]}" >> "$runs/ls2.log" 2>&1 &
echo $! > "$runs/ls2.pid"
echo "ls2 started $(date -u +%FT%TZ) pid $(cat "$runs/ls2.pid")" >> "$st/events.txt"
wait
echo "ls2 ended $(date -u +%FT%TZ)" >> "$st/events.txt"
