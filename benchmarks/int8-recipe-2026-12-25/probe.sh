#!/usr/bin/env bash
# The int8 variants of the plan (README.txt) made from FP32 (the bundled model's fp32 folder) calibrated on
# CALIB, and each scored with undemon-eval depth on every frame of WORK's heldout and heldout-wide drives
# (128x256, the runtime's auto precision: OpenVINO int8 on this CPU), beside the bundled model as shipped
# (models/default) and its fp32 folder (OpenVINO bf16). The variants' model folders go to MODELS (outside the
# repository, about 10 MB each); the raw outputs to OUT/NAME/ (each file with its command).
#   Usage: probe.sh FP32 CALIB WORK MODELS OUT
set -euo pipefail
fp32=$(cd "${1:?FP32}" && pwd); calib=$(cd "${2:?CALIB}" && pwd); work=$(cd "${3:?WORK}" && pwd)
models=$(mkdir -p "${4:?MODELS}" && cd "$4" && pwd); out=$(mkdir -p "${5:?OUT}" && cd "$5" && pwd); here=$(cd "$(dirname "$0")" && pwd); repo=$(cd "$here/../.." && pwd)
for spec in minmax-64:64:minmax minmax-256:256:minmax percentile-64:64:percentile entropy-64:64:entropy; do
  IFS=: read -r name frames method <<< "$spec"
  [ -d "$models/$name" ] || { mkdir -p "$out/$name"
    echo "\$ python variant.py FP32 CALIB MODELS/$name --frames $frames --method $method" > "$out/$name/export.txt"
    python "$here/variant.py" "$fp32" "$calib" "$models/$name" --frames "$frames" --method "$method" >> "$out/$name/export.txt" 2>&1; }
done
for set in heldout heldout-wide; do
  split=$work/$set/eval_frames.txt
  "$repo/benchmarks/eval_frames.sh" "$work/$set"
  for spec in shipped="$repo/models/default" bf16="$fp32" minmax-64= minmax-256= percentile-64= entropy-64=; do
    name=${spec%%=*}; model=${spec#*=}; [ -n "$model" ] || model=$models/$name
    f=$out/$name/depth_$set; mkdir -p "$out/$name"; [ -f "$f.txt" ] && continue
    echo "\$ undemon-eval depth --data WORK/$set --split WORK/$set/eval_frames.txt --gt-source png --model $name" > "$f.tmp"
    undemon-eval depth --data "$work/$set" --split "$split" --gt-source png --model "$model" --json "$f.json" 2>&1 \
      | grep -v "^depth: [0-9]*/" >> "$f.tmp" && mv "$f.tmp" "$f.txt"
  done
done
grep -rlZ -e "$work" -e "$calib" -e "$fp32" -e "$out" -e "$models" -e "$repo/" "$out" --include=*.txt --include=*.json | xargs -0 -r sed -i \
  -e "s#$out#OUT#g" -e "s#$models#MODELS#g" -e "s#$work#WORK#g" -e "s#$calib#CALIB#g" -e "s#$fp32#FP32#g" -e "s#$repo/##g"
echo "wrote $out"
