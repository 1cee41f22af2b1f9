#!/usr/bin/env bash
# Rebuild the bundled default model from scratch on a CPU (models/README.md explains each step).
# Usage: models/build_default.sh [WORK_DIR]   (WORK_DIR default: ./build-default; ~1.5 GB of data)
set -euo pipefail
work=${1:-build-default}
here=$(cd "$(dirname "$0")" && pwd)
mkdir -p "$work"

# 1. Synthetic stereo street video in KITTI layouts: 10 drives x 160 frames at 128x256
#    (drives 0-7 train, 8 val, 9 test; see synth.json).
[ -f "$work/synth/synth.json" ] || \
  undemon-synth "$work/synth" --layout both --sequences 10 --frames 160 --height 128 --width 256 --seed 0

# 2. Train (1/4 width, 128x256, batch 4, the paper's losses and schedule over 4000 steps);
#    STOP_AT is the step the shipped model stopped at (its 55-minute CPU budget).
STOP_AT=${STOP_AT:-}
args=(--data "$work/synth" --out "$work/run" --height 128 --width 256 --width-mult 0.25 --batch-size 4
      --steps 4000 --checkpoint-every 250 --val-every 500)
[ -n "$STOP_AT" ] && args+=(--stop-at "$STOP_AT")
[ -f "$work/run/last.pt" ] && args+=(--resume)
undemon-train "${args[@]}"

# 3. Export fp32 + int8 (calibrated on training frames).
undemon-export "$work/run/last.pt" --out "$work/default" --int8 --calib "$work/synth/sequences/00/image_2"

# 4. Held-out metrics (drive 9, never trained on).
undemon-eval depth --data "$work/synth" --split "$work/synth/splits/test_files.txt" --model "$work/default" \
  --gt-source png --crop none --json "$work/eval_depth.json"
undemon-eval pose --seq-dir "$work/synth/sequences/09" --gt "$work/synth/poses/09.txt" --model "$work/default" \
  --snippet 3 --json "$work/eval_pose.json"
echo "built $work/default; copy it to $here/default to ship it"
