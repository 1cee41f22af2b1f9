#!/usr/bin/env bash
# Rebuild the bundled default model from scratch on a CPU (models/README.md explains each step).
# Usage: models/build_default.sh [WORK_DIR]   (WORK_DIR default: ./build-default; ~2 GB of data)
# Each step is skipped when its output exists, so the script resumes where it stopped.
set -euo pipefail
work=${1:-build-default}
here=$(cd "$(dirname "$0")" && pwd)
bench=$(cd "$here/../benchmarks" && pwd)
mkdir -p "$work"

# 1. Synthetic stereo street video (preset train: 0-2 m a frame with stops, curves both ways,
#    bumps, exposure jumps, photographic textures): 26 drives x 180 frames at 128x256
#    (drives 0-23 train, 24 val, 25 test), and held-out drives never trained on.
[ -f "$work/synth/synth.json" ] || \
  undemon-synth "$work/synth" --layout both --sequences 26 --frames 180 --height 128 --width 256 --seed 0 --workers 2
[ -f "$work/heldout/synth.json" ] || \
  undemon-synth "$work/heldout" --layout both --preset heldout --sequences 3 --frames 150 --height 128 --width 256 --seed 0
[ -f "$work/heldout-wide/synth.json" ] || \
  undemon-synth "$work/heldout-wide" --layout both --preset heldout-wide --sequences 2 --frames 150 --height 128 --width 256 --seed 0
# The first version of the rich presets drives the camera through an obstacle in 4% of the frames:
# leave those (and their snippet neighbours) out of the split lists.
for s in train val test; do
  [ -f "$work/synth/splits/${s}_files_all.txt" ] || {
    cp "$work/synth/splits/${s}_files.txt" "$work/synth/splits/${s}_files_all.txt"
    python "$bench/clean_split.py" "$work/synth" "$work/synth/splits/${s}_files_all.txt" "$work/synth/splits/${s}_files.txt"; }
done

# 2. Train: DispNet at 1/4 and 1/2 width side by side (one thread each: equal wall-clock), PoseNet
#    at the paper's full width, bf16 autocast where the CPU has it, compiled loss, 68 minutes each
#    (the split lists cleaned first). Rerunning resumes a stopped run.
for w in 0.25 0.5; do
  steps=$([ "$w" = 0.25 ] && echo "${STEPS_Q:-6000}" || echo "${STEPS_H:-5000}")
  args=(--data "$work/synth" --out "$work/run-w$w" --height 128 --width 256 --width-mult "$w" --pose-width-mult 1.0
        --batch-size 4 --steps "$steps" --checkpoint-every 250 --val-every 250 --threads 1 --compile-loss
        --log-every 50 --time-budget "${BUDGET_MIN:-68}")
  [ -f "$work/run-w$w/last.pt" ] && args+=(--resume)
  undemon-train "${args[@]}" > "$work/run-w$w.log" 2>&1 &
done
wait

# 3. Export fp32 + int8 (calibrated on training frames) of the width that models/README.md chose
#    (1/4: the 1/2-width files do not fit the 40 MB budget of models/).
W=${W:-0.25}
# int8 calibration frames spread over every training drive: one drive's frames (the first build)
# cost +5.5% held-out Abs Rel against fp32, all 26 drives +0.0% (models/README.md)
undemon-export "$work/run-w$W/last.pt" --out "$work/default" --int8 --calib "$work/synth/sequences" --calib-frames 64

# 4. Held-out metrics (every command and its output: models/eval_default.sh).
"$here/eval_default.sh" "$work/default" "$work" "$work/eval"
echo "built $work/default (held-out metrics in $work/eval); copy it to $here/default to ship it"
