#!/usr/bin/env bash
# The data folders the depth studies and the ship check read, rendered again on a fresh machine
# (each skipped when its synth.json exists; the same --seed gives the same bytes):
#   ROOT/data512/{heldout,heldout-wide}   256x512 held-out drives, with their eval_frames.txt (score.sh),
#   ROOT/data512/baseline-synth            (real_streets.py's row-mean baseline),
#   ROOT/data_geo/{heldout,heldout-wide,heldout-close}   128x256 held-out drives (ship_check.sh's WORK),
#   ROOT/data_tall/train, ROOT/data_lanes/train   (256x512 training drives, seed 11) and
#   ROOT/data_lanes_mix                    (the lanes study's 68 drives: study-2026-12-24-leafy-mix/make_data.sh).
#   Usage: render_study_data.sh [ROOT]   (default /work; about 50 minutes on two cores, AMD EPYC family 26)
set -euo pipefail
root=${1:-/work}; here=$(cd "$(dirname "$0")" && pwd)
synth() { local out=$1; shift; [ -f "$out/synth.json" ] || undemon-synth "$out" "$@" --workers 2; }
synth "$root/data512/heldout" --layout both --preset heldout --sequences 3 --frames 150 --height 256 --width 512 --seed 0
synth "$root/data512/heldout-wide" --layout both --preset heldout-wide --sequences 2 --frames 150 --height 256 --width 512 --seed 0
# every frame of each held-out drive, less any inside an object (the split models/eval_default.sh reads)
"$here/../eval_frames.sh" "$root/data512/heldout"; "$here/../eval_frames.sh" "$root/data512/heldout-wide"
synth "$root/data512/baseline-synth" --layout raw --sequences 4 --frames 20 --height 128 --width 256 --seed 0 --preset train
for set in heldout:3 heldout-wide:2 heldout-close:3; do
  synth "$root/data_geo/${set%:*}" --layout both --preset "${set%:*}" --sequences "${set#*:}" --frames 150 --height 128 --width 256 --seed 0
done
synth "$root/data_tall/train" --layout raw --preset train-tall --sequences 40 --frames 100 --height 256 --width 512 --seed 11
synth "$root/data_lanes/train" --layout raw --preset train-lanes --sequences 40 --frames 100 --height 256 --width 512 --seed 11
[ -d "$root/data_lanes_mix" ] || "$here/study-2026-12-24-leafy-mix/make_data.sh" "$root/data_tall/train" "$root/data_lanes/train" "$root/data_lanes_mix"
