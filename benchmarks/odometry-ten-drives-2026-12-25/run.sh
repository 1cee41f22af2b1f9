#!/usr/bin/env bash
# The default odometry (--method auto) of model folders on every drive of WORK10's sequences (the ten held-out drives
# of this probe's README), into OUT/NAME/pose_SEQ.{txt,json}; a NAME with a done file is skipped.
#   Usage: run.sh WORK10 OUT NAME=MODEL_DIR ...
set -euo pipefail
work=$(cd "${1:?WORK10}" && pwd); out=$(mkdir -p "${2:?OUT}" && cd "$2" && pwd); shift 2
repo=$(cd "$(dirname "$0")/../.." && pwd)
for spec in "$@"; do
  name=${spec%%=*}; model=$(cd "${spec#*=}" && pwd); dir=$out/$name
  [ -f "$dir/done" ] && continue
  mkdir -p "$dir"
  for seq in $(ls "$work/sequences"); do
    f=$dir/pose_$seq
    echo "\$ undemon-eval pose --gt poses/$seq.txt --seq-dir sequences/$seq --method auto --snippet 3 --model MODEL" > "$f.txt"
    undemon-eval pose --gt "$work/poses/$seq.txt" --seq-dir "$work/sequences/$seq" --method auto --model "$model" \
      --snippet 3 --json "$f.json" >> "$f.txt" 2>&1
  done
  echo "model: $name (${spec#*=})" > "$dir/model.txt"
  grep -rlZ -e "$work" -e "$model" -e "$repo/" "$dir" | xargs -0 -r sed -i -e "s#$work#WORK10#g" -e "s#$model#MODEL#g" \
    -e "s#$repo/##g"
  date -u +%FT%TZ > "$dir/done"
done
echo "wrote $out"
