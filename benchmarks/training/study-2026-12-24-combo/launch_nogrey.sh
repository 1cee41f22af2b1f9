#!/usr/bin/env bash
# The combined run without grey snippets, stopped at step 8000: the probe of whether the 20% grey
# snippets, rather than the drives, moved the nine real frames. Usage: launch_nogrey.sh DATA RUNS INIT
set -uo pipefail
data=$1; runs=$2; init=$3
st=$(cd "$(dirname "$0")" && pwd)
mkdir -p "$runs"
if [ -f "$runs/nogrey/last.pt" ]; then start=(--resume); else start=(--init "$init"); fi
nice -n 2 undemon-train --data "$data" --stereo-only --config "$st/study.toml" --lr 5e-5 --batch-size 4 \
  --steps 40000 --time-budget "${BUDGET_MIN:-55}" --stop-at 8000 --threads 1 --compile-loss --colour-augment wide \
  --height 128 --width 256 --log-every 50 --val-every 1000 --checkpoint-every 500 \
  --out "$runs/nogrey" "${start[@]}" >> "$runs/nogrey.log" 2>&1 &
echo $! > "$runs/nogrey.pid"
echo "nogrey started $(date -u +%FT%TZ) pid $(cat "$runs/nogrey.pid")" >> "$st/events.txt"
wait
echo "nogrey ended $(date -u +%FT%TZ)" >> "$st/events.txt"
