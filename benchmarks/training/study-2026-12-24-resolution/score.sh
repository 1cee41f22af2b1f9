#!/usr/bin/env bash
# One DispNet scored, in OUT/: a checkpoint's fp32 export (or a model folder as it is), then
#  - real/: benchmarks/real_streets.py at fp32 (the nine real KITTI object frames, the stereo pair,
#    the grey drive), its picture files removed unless KEEP_FIGURES=1;
#  - depth_SET.{txt,json}: undemon-eval depth on the held-out drives rendered at 256x512 (every
#    frame, metric, no median scaling; the runtime's auto precision: OpenVINO bf16 for an fp32-only
#    folder on this CPU, the same for every model scored here);
#  - bias_heldout.txt: the far-field disparity offset (benchmarks/depth-bias-2026-12-18/bias_probe.py, fp32).
#   score.sh CKPT|MODEL_DIR OUT     (REAL: the real_kitti folder; DATA: the folder of heldout/, heldout-wide/, baseline-synth/)
set -uo pipefail
ck=${1:?CKPT}; o=${2:?OUT}
real=${REAL:?the real_kitti folder}; data=${DATA:-/work/data512}
main=$(cd "$(dirname "$0")/../../.." && pwd)
cd "$main"
[ -f "$o/done" ] && exit 0
mkdir -p "$o"
if [ -d "$ck" ]; then model=$ck; else
  undemon-export "$ck" --out "$o/model" > "$o/export.txt" 2>&1 || { echo "export failed: $ck"; exit 1; }
  model=$o/model
fi
rm -rf "$o/real"
python benchmarks/real_streets.py --data "$real" --model "$model" --out "$o/real" --precision fp32 \
  --synth "$data/baseline-synth" > "$o/real_streets.stdout.txt" 2>&1
[ "${KEEP_FIGURES:-0}" = 1 ] || rm -f "$o"/real/*.png
for set in heldout heldout-wide; do
  undemon-eval depth --data "$data/$set" --split "$data/$set/eval_frames.txt" --gt-source png \
    --model "$model" --json "$o/depth_$set.json" 2>&1 | grep -v "^depth: [0-9]*/" > "$o/depth_$set.txt"
done
python benchmarks/depth-bias-2026-12-18/bias_probe.py "$data/heldout" "$data/heldout/eval_frames.txt" \
  --model "$model" --precision fp32 > "$o/bias_heldout.txt" 2>&1 && date -u +%FT%TZ > "$o/done"
rm -rf "$o/model/"*.onnx  # the export is rebuilt from the checkpoint; its model.json stays
