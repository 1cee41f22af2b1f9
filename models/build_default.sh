#!/usr/bin/env bash
# Continue the bundled default model on freshly rendered drives, as its last run was made
# (models/README.md explains each step; benchmarks/training/run-2026-12-16-1908-residential/ holds
# that run's commands, data and learning curve).
# Usage: models/build_default.sh [WORK_DIR]   (WORK_DIR default: ./build-default; ~1 GB of data)
# Each step is skipped when its output exists, so the script resumes where it stopped.
# INIT (default: models/default) is the model whose weights training starts from; STEPS (7000) the
# schedule, BUDGET_MIN (82) the wall-clock limit of one training start.
set -euo pipefail
work=${1:-build-default}
here=$(cd "$(dirname "$0")" && pwd)
bench=$(cd "$here/../benchmarks" && pwd)
init=${INIT:-$here/default}
mkdir -p "$work"

# 1. Synthetic stereo street video with the generator of this checkout (preset train: residential
#    streets 3 in 4, parked cars, trees, lens effects, 0-2 m a frame with stops): 26 drives x 100
#    frames at 128x256 (drives 0-23 train, 24 val, 25 test), and the held-out drives.
[ -f "$work/synth/synth.json" ] || \
  undemon-synth "$work/synth" --layout raw --sequences 26 --frames 100 --height 128 --width 256 --seed 0 --workers 2
[ -f "$work/heldout/synth.json" ] || \
  undemon-synth "$work/heldout" --layout both --preset heldout --sequences 3 --frames 150 --height 128 --width 256 --seed 0
[ -f "$work/heldout-wide/synth.json" ] || \
  undemon-synth "$work/heldout-wide" --layout both --preset heldout-wide --sequences 2 --frames 150 --height 128 --width 256 --seed 0
# Drop any frame where the camera sits inside an object (none in the 2026-12-16 drives).
for s in train val test; do
  [ -f "$work/synth/splits/${s}_files_all.txt" ] || {
    cp "$work/synth/splits/${s}_files.txt" "$work/synth/splits/${s}_files_all.txt"
    python "$bench/clean_split.py" "$work/synth" "$work/synth/splits/${s}_files_all.txt" "$work/synth/splits/${s}_files.txt"; }
done
# The raw layout keeps each drive's poses beside it; the pose baselines read them as poses/NN.txt.
mkdir -p "$work/synth/poses"
i=0
for d in $(ls "$work/synth/2000_01_01" | grep drive); do
  ln -sfn "../2000_01_01/$d/poses.txt" "$work/synth/poses/$(printf %02d $i).txt"; i=$((i + 1))
done

# 2. Train from the bundled weights (--init: a fresh Adam, the network's shape from the weights),
#    one thread, compiled loss, halvings at 3/5 and 4/5 of STEPS. Rerunning resumes a stopped run.
args=(--data "$work/synth" --out "$work/run" --batch-size 4 --steps "${STEPS:-7000}" --checkpoint-every 250
      --val-every 250 --threads 1 --compile-loss --log-every 50 --time-budget "${BUDGET_MIN:-82}" --lr 1e-4)
if [ -f "$work/run/last.pt" ]; then args+=(--resume); else args+=(--init "$init"); fi
undemon-train "${args[@]}" > "$work/run.log" 2>&1

# 3. Export fp32 + int8, calibrated on 64 frames spread over every training drive (one drive's
#    frames cost a model 5.5% held-out Abs Rel: benchmarks/runtime-2026-12-15/accuracy.txt).
undemon-export "$work/run/last.pt" --out "$work/default" --int8 --calib "$work/synth/2000_01_01" --calib-frames 64

# 4. Held-out metrics (every command and its output: models/eval_default.sh).
"$here/eval_default.sh" "$work/default" "$work" "$work/eval"
echo "built $work/default (held-out metrics in $work/eval); copy it to $here/default to ship it"
