#!/usr/bin/env bash
# The study's data folder of links: TALL's 40 drives as drives 0-39 and LEAFY's 28 residential drives as 100-139,
# their split lists joined.   Usage: make_data.sh TALL LEAFY OUT   (TALL, LEAFY: raw-layout folders, seed 11)
set -euo pipefail
tall=$1; leafy=$2; M=$3; mkdir -p "$M/2000_01_01" "$M/splits"
RES=$(python -c "from undemon.data.synth.sequence import drive_layout as d
print(*[k for k in range(40) if d(11, k, 100, 'train-leafy').residential])")  # the 28 residential drives
for f in calib_cam_to_cam.txt calib_velo_to_cam.txt; do
  cmp "$tall/2000_01_01/$f" "$leafy/2000_01_01/$f"; ln -s "$tall/2000_01_01/$f" "$M/2000_01_01/$f"
done
for k in $(seq 0 39); do n=$(printf %04d "$k"); ln -s "$tall/2000_01_01/2000_01_01_drive_${n}_sync" "$M/2000_01_01/"; done
for k in $RES; do
  ln -s "$leafy/2000_01_01/2000_01_01_drive_$(printf %04d "$k")_sync" "$M/2000_01_01/2000_01_01_drive_$(printf %04d $((100 + k)))_sync"
done
pat=$(for k in $RES; do printf "drive_%04d_sync|" "$k"; done | sed 's/|$//')
for s in train val test; do
  cp "$tall/splits/${s}_files.txt" "$M/splits/${s}_files.txt"
  grep -E "$pat" "$leafy/splits/${s}_files.txt" | sed -E 's/drive_00([0-9]{2})_sync/drive_01\1_sync/' >> "$M/splits/${s}_files.txt"
done
