#!/usr/bin/env bash
# The DispNet trained on on KITTI-like street types (the kitti-mix preset) with a share of grey
# snippets, at 128x256, from the resolution study's l256 final weights; one thread at nice 2.
# Usage: launch.sh DATA RUNS INIT   (DATA: undemon-synth --layout raw --preset kitti-mix output;
#        RUNS: a folder for the run; INIT: the checkpoint or model folder to start from)
set -uo pipefail
data=$1; runs=$2; init=$3
st=$(cd "$(dirname "$0")" && pwd)
mkdir -p "$runs"
if [ -f "$runs/mix/last.pt" ]; then start=(--resume); else start=(--init "$init"); fi
nice -n 2 undemon-train --data "$data" --stereo-only --config "$st/study.toml" --lr 5e-5 --batch-size 4 \
  --steps 40000 --time-budget "${BUDGET_MIN:-130}" --threads 1 --compile-loss --colour-augment wide \
  --grey-augment 0.2 --height 128 --width 256 --log-every 50 --val-every 1000 --checkpoint-every 500 \
  --out "$runs/mix" "${start[@]}" >> "$runs/mix.log" 2>&1 &
echo $! > "$runs/mix.pid"
echo "mix started $(date -u +%FT%TZ) pid $(cat "$runs/mix.pid")" >> "$st/events.txt"
wait
echo "mix ended $(date -u +%FT%TZ)" >> "$st/events.txt"
