#!/usr/bin/env bash
# The resolution study's l256 arm (undemon-train --init models/default --stereo-only, its study.toml:
# seed 8; lr 5e-5, batch 4, 20000 steps, compiled loss, wide colour augmentation, 128x256) run as
# NAME of the study folder STUDY with that study's own OPTIONs, one thread at nice 2, for BUDGET_MIN
# minutes; RUNS/NAME resumes when it holds a checkpoint; its start and end go to STUDY/events.txt.
#   Usage: l256_arm.sh STUDY NAME BUDGET_MIN DATA RUNS [OPTION...]   (from the repository root)
set -uo pipefail
st=${1:?STUDY}; name=${2:?NAME}; budget=${3:?BUDGET_MIN}; data=${4:?DATA}; runs=${5:?RUNS}; shift 5
res="$(cd "$(dirname "$0")" && pwd)/study-2026-12-24-resolution"
mkdir -p "$runs"
if [ -f "$runs/$name/last.pt" ]; then start=(--resume); else start=(--init models/default); fi
nice -n 2 undemon-train --data "$data" --stereo-only --config "$res/study.toml" --lr 5e-5 --batch-size 4 \
  --steps 20000 --time-budget "$budget" --threads 1 --compile-loss --colour-augment wide \
  --log-every 50 --val-every 500 --checkpoint-every 250 --height 128 --width 256 "$@" \
  --out "$runs/$name" "${start[@]}" >> "$runs/$name.log" 2>&1 &
echo $! > "$runs/$name.pid"
echo "$name started $(date -u +%FT%TZ) pid $(cat "$runs/$name.pid")" >> "$st/events.txt"
wait
echo "$name ended $(date -u +%FT%TZ)" >> "$st/events.txt"
