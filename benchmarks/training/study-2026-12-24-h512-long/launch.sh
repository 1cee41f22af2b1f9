#!/usr/bin/env bash
# The resolution study's 256x512 arm (h512) continued from its last checkpoint with its own saved
# options (--resume), one thread at nice 2, for BUDGET_MIN minutes (default 150).
# Usage: launch.sh DATA RUNS   (DATA: the resolution study's drives, /train; RUNS: the resolution study's run folder, holding h512/last.pt)
set -uo pipefail
data=${1:?DATA}; runs=${2:?RUNS}
st=$(cd "$(dirname "$0")" && pwd)
[ -f "$runs/h512/last.pt" ] || { echo "no $runs/h512/last.pt"; exit 1; }
nice -n 2 undemon-train --data "$data" --out "$runs/h512" --resume --threads 1 --compile-loss --log-every 50 \
  --time-budget "${BUDGET_MIN:-150}" >> "$runs/h512-long.log" 2>&1 &
echo $! > "$runs/h512-long.pid"
echo "h512 resumed $(date -u +%FT%TZ) pid $(cat "$runs/h512-long.pid")" >> "$st/events.txt"
wait
echo "h512 ended $(date -u +%FT%TZ)" >> "$st/events.txt"
