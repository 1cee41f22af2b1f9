#!/usr/bin/env bash
# A depth checkpoint measured as the bundled model is measured before a ship, without touching models/default.
#   ship_check.sh CKPT MODEL_OUT OUT
# MODEL_OUT (outside the repo): CKPT's depth export with int8 (calibrated on CALIB, 64 frames) composed with the
# bundled pose network (benchmarks/compose_bundle.py); a folder that could be copied into models/default.
# OUT: the raw outputs, each with the command that made it:
#  - default_eval/: BASELINES=0 models/eval_default.sh (held-out depth at the runtime's auto precision, the default
#    odometry per drive) on WORK, as models/default_eval/ holds it for the bundled model;
#  - real-streets/, real-streets-int8/: benchmarks/real_streets.py at fp32 and int8, the picture files removed;
#  - geometric-odometry/: the geometric odometry report's eval_methods.sh (WORK) and real_and_sample.sh (the real
#    drive), and its table.py.
# Paths of this machine are written as WORK, REAL_KITTI, SYNTH, CALIB, MODEL and OUT in the outputs, the repo's relative to it.
# Environment: REAL (the real_kitti folder), WORK (128x256 held-out drives), CALIB (a training day folder),
# SYNTH (the 256x512 baseline-synth folder for real_streets.py's row-mean baseline).
set -euo pipefail
ck=${1:?CKPT}; model=${2:?MODEL_OUT}; out=${3:?OUT}
real=${REAL:?the real_kitti folder}; work=${WORK:?the 128x256 held-out drives}; calib=${CALIB:?a training day folder}
synth=${SYNTH:?the baseline-synth folder}
repo=$(cd "$(dirname "$0")/.." && pwd); geo=$repo/benchmarks/geometric-odometry-2026-12-24-1101
mkdir -p "$out"; out=$(cd "$out" && pwd)
if [ ! -f "$model/model.json" ]; then
  undemon-export "$ck" --out "$model.depth" --int8 --calib "$calib" --calib-frames 64 > "$out/export.txt" 2>&1
  python "$repo/benchmarks/compose_bundle.py" "$model.depth" "$repo/models/default" "$model" >> "$out/export.txt"
fi
BASELINES=0 "$repo/models/eval_default.sh" "$model" "$work" "$out/default_eval" > /dev/null
for precision in fp32 int8; do
  dir=$out/real-streets; [ $precision = fp32 ] || dir=$out/real-streets-int8
  python "$repo/benchmarks/real_streets.py" --data "$real" --model "$model" --out "$dir" --precision $precision \
    --synth "$synth" > "$dir.stdout.txt" 2>&1
  rm -f "$dir"/*.png
done
MODEL=$model "$geo/eval_methods.sh" "$work" "$out/geometric-odometry/heldout" > /dev/null
MODEL=$model "$geo/real_and_sample.sh" "$real/odometry_grey_0x" "$out/geometric-odometry/real" > /dev/null
python "$geo/table.py" "$out/geometric-odometry/heldout" > "$out/geometric-odometry/table.txt"
grep -rlZ -e "$real" -e "$work" -e "$synth" -e "$model" -e "$out" -e "$calib" -e "$repo/" "$out" | xargs -0 -r sed -i \
  -e "s#$out#OUT#g" -e "s#$model#MODEL#g" -e "s#$real#REAL_KITTI#g" -e "s#$work#WORK#g" -e "s#$synth#SYNTH#g" \
  -e "s#$calib#CALIB#g" -e "s#$repo/##g"
echo "wrote $out"
