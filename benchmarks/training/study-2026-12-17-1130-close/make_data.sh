#!/usr/bin/env bash
# The close-street study's data, from the sharpness study's (its make_data.sh first):
#   /work/data7/seed0 and /work/data7/new: the 26 + 76 drives of /work/data5/synth and /work/data6/new
#     as preset train-close draws them (close streets rendered, the rest linked);
#   /work/data7/synth: merged as the data study's merge_data.sh merges data6/synth (9800 training snippets);
#   /work/data4/heldout-close: the close streets among drives 0-9 of preset heldout-close, 150 frames.
set -euo pipefail
. /work/venv/bin/activate
cd /work/main
here=benchmarks/training/study-2026-12-17-1130-close
bench=/work/main/benchmarks
[ -d /work/data4/heldout-close ] || python $here/render_close.py /work/data4/heldout /work/data4/heldout-close \
  --preset heldout-close --seed 0 --sequences 10 --frames 150 --layout both --only-close
[ -f /work/data7/seed0/synth.json ] || python $here/render_close.py /work/data5/synth /work/data7/seed0 \
  --preset train-close --seed 0 --sequences 26 --frames 100
w=/work/data7/seed0
for s in train val test; do  # clean again from the full lists: the close drives are new
  python "$bench/clean_split.py" "$w" "$w/splits/${s}_files_all.txt" "$w/splits/${s}_files.txt"
done
rm -rf $w/poses; mkdir -p $w/poses; i=0
for d in $(ls $w/2000_01_01 | grep drive); do ln -sfn "../2000_01_01/$d/poses.txt" "$w/poses/$(printf %02d $i).txt"; i=$((i + 1)); done
[ -f /work/data7/new/synth.json ] || python $here/render_close.py /work/data6/new /work/data7/new \
  --preset train-close --seed 2 --sequences 76 --frames 100
mkdir -p /work/data7/new/poses
for i in $(seq 0 75); do ln -sfn "../2000_01_01/2000_01_01_drive_$(printf %04d $i)_sync/poses.txt" "/work/data7/new/poses/$(printf %02d $i).txt"; done
SRC=/work/data7/seed0 NEW=/work/data7/new OUT=/work/data7/synth bash $bench/training/study-2026-12-17-0242-data/merge_data.sh
echo "data done $(date -u +%FT%TZ)"
