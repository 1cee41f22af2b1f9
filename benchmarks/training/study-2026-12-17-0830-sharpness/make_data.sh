#!/usr/bin/env bash
# Rebuild the data of the 2026-12-17 data study on a fresh machine: data4 (held-out), data5 (26 drives seed 0), data6 (100 drives)
set -euo pipefail
. /work/venv/bin/activate
cd /work/main
bench=/work/main/benchmarks
w=/work/data5
[ -f $w/synth/synth.json ] || undemon-synth $w/synth --layout raw --sequences 26 --frames 100 --height 128 --width 256 --seed 0 --workers 2
for s in train val test; do
  [ -f "$w/synth/splits/${s}_files_all.txt" ] || {
    cp "$w/synth/splits/${s}_files.txt" "$w/synth/splits/${s}_files_all.txt"
    python "$bench/clean_split.py" "$w/synth" "$w/synth/splits/${s}_files_all.txt" "$w/synth/splits/${s}_files.txt"; }
done
mkdir -p $w/synth/poses; i=0
for d in $(ls $w/synth/2000_01_01 | grep drive); do ln -sfn "../2000_01_01/$d/poses.txt" "$w/synth/poses/$(printf %02d $i).txt"; i=$((i + 1)); done
[ -f /work/data4/heldout/synth.json ] || undemon-synth /work/data4/heldout --layout both --preset heldout --sequences 3 --frames 150 --height 128 --width 256 --seed 0 --workers 2
[ -f /work/data4/heldout-wide/synth.json ] || undemon-synth /work/data4/heldout-wide --layout both --preset heldout-wide --sequences 2 --frames 150 --height 128 --width 256 --seed 0 --workers 2
[ -f /work/data6/new/synth.json ] || undemon-synth /work/data6/new --layout raw --sequences 76 --frames 100 --height 128 --width 256 --seed 2 --workers 2
bash $bench/training/study-2026-12-17-0242-data/merge_data.sh
echo "data done $(date -u +%FT%TZ)"
