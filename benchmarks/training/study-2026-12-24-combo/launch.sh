#!/usr/bin/env bash
# The DispNet trained on the residential drives built close (train-close) and the KITTI-like street types
# (kitti-mix) together, with a share of grey snippets, at 128x256, from the resolution study's l256 final;
# one thread at nice 2. Usage: launch.sh DATA RUNS INIT   (DATA: a raw-layout folder of both sets of drives)
set -uo pipefail
data=$1; runs=$2; init=$3
st=$(cd "$(dirname "$0")" && pwd)
mkdir -p "$runs"
if [ -f "$runs/combo/last.pt" ]; then start=(--resume); else start=(--init "$init"); fi
nice -n 2 undemon-train --data "$data" --stereo-only --config "$st/study.toml" --lr 5e-5 --batch-size 4 \
  --steps 40000 --time-budget "${BUDGET_MIN:-55}" --threads 1 --compile-loss --colour-augment wide \
  --grey-augment 0.2 --height 128 --width 256 --log-every 50 --val-every 1000 --checkpoint-every 500 \
  --out "$runs/combo" "${start[@]}" >> "$runs/combo.log" 2>&1 &
echo $! > "$runs/combo.pid"
echo "combo started $(date -u +%FT%TZ) pid $(cat "$runs/combo.pid")" >> "$st/events.txt"
wait
echo "combo ended $(date -u +%FT%TZ)" >> "$st/events.txt"
