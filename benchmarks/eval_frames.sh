#!/usr/bin/env bash
# SET/eval_frames.txt for a held-out drive folder of undemon-synth (--layout both): every left frame of every drive
# (SET/all_frames.txt), less any where the camera sits inside an object (clean_split.py); kept when it exists.
#   Usage: eval_frames.sh SET
set -euo pipefail
set_dir=${1:?SET}; bench=$(cd "$(dirname "$0")" && pwd)
[ -f "$set_dir/eval_frames.txt" ] && exit 0
for d in $(ls "$set_dir/2000_01_01" | grep drive); do
  frames=$(ls "$set_dir/2000_01_01/$d/image_02/data" | wc -l)
  for i in $(seq 0 $((frames - 1))); do echo "2000_01_01/$d $i l"; done
done > "$set_dir/all_frames.txt"
python "$bench/clean_split.py" "$set_dir" "$set_dir/all_frames.txt" "$set_dir/eval_frames.txt"
