#!/usr/bin/env bash
# The default odometry (--method auto) on the held-out drives for checkpoints of a run: each CKPT exported without
# int8 (fp32 files: OpenVINO runs them in bf16 on a CPU with it), composed with the bundled pose network
# (benchmarks/compose_bundle.py), then undemon-eval pose --seq-dir --method auto --snippet 3 on every drive of
# heldout, heldout-wide and heldout-close (WORK: the 128x256 held-out drives), into OUT/NAME/pose_SET_SEQ.{txt,json};
# NAME "bundled" runs models/default without its int8 file the same way. A diagnosis, no decision.
#   Usage: odometry_curve.sh WORK OUT NAME=CKPT|bundled ...
set -euo pipefail
work=$(cd "${1:?WORK}" && pwd); out=$(mkdir -p "${2:?OUT}" && cd "$2" && pwd); shift 2
repo=$(cd "$(dirname "$0")/../../.." && pwd); tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
for spec in "$@"; do
  name=${spec%%=*}; ck=${spec#*=}; dir=$out/$name
  [ -f "$dir/done" ] && continue
  mkdir -p "$dir"; rm -rf "$tmp/model" "$tmp/model.depth"
  if [ "$ck" = bundled ]; then
    mkdir "$tmp/model"; cp "$repo/models/default/disp.onnx" "$repo/models/default/pose.onnx" "$repo/models/default/model.json" "$tmp/model/"
    echo "models/default without disp_int8.onnx" > "$dir/export.txt"
  else
    undemon-export "$ck" --out "$tmp/model.depth" > "$dir/export.txt" 2>&1
    python "$repo/benchmarks/compose_bundle.py" "$tmp/model.depth" "$repo/models/default" "$tmp/model" >> "$dir/export.txt"
    echo "checkpoint: $(basename "$(dirname "$ck")")/$(basename "$ck")" >> "$dir/export.txt"
  fi
  for set in heldout heldout-wide heldout-close; do
    for seq in $(ls "$work/$set/sequences"); do
      f=$dir/pose_${set}_$seq
      echo "\$ undemon-eval pose --gt $set/poses/$seq.txt --seq-dir $set/sequences/$seq --method auto --snippet 3" > "$f.txt"
      undemon-eval pose --gt "$work/$set/poses/$seq.txt" --seq-dir "$work/$set/sequences/$seq" --method auto \
        --model "$tmp/model" --snippet 3 --json "$f.json" >> "$f.txt" 2>&1
    done
  done
  grep -rlZ -e "$work" -e "$tmp" -e "$repo/" "$dir" | xargs -0 -r sed -i -e "s#$work#WORK#g" -e "s#$tmp#TMP#g" -e "s#$repo/##g"
  date -u +%FT%TZ > "$dir/done"
done
echo "wrote $out"
