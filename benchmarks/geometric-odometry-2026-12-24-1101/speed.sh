#!/usr/bin/env bash
# Odometry speed of --method network and --method geometric (the depth network on every frame) at 1242x375, in
# the same run, alternating A-B-B-A (twice), with the real CLI: undemon-infer odometry's "frames/s" (decoding
# and writing included).
# Usage: speed.sh SEQ_DIR > speed-DATE-HHMM.txt   (SEQ_DIR: 1242x375 frames, e.g.
#   undemon-synth DIR --layout odometry --preset heldout --sequences 1 --frames 60 --height 375 --width 1242 --seed 0)
set -euo pipefail
seq=$1; work=$(mktemp -d); trap 'rm -rf "$work"' EXIT
echo "date: $(date -u +%Y-%m-%dT%H:%MZ)"
echo "cpu: $(lscpu | sed -n 's/^Model name: *//p'), $(nproc) cores; load average at start: $(cut -d' ' -f1-3 /proc/loadavg)"
echo "frames: $(ls "$seq/image_2" | wc -l) of $(python -c "import cv2,sys,glob;i=cv2.imread(sorted(glob.glob(sys.argv[1]+'/image_2/*.png'))[0]);print(f'{i.shape[1]}x{i.shape[0]}')" "$seq")"
for round in 1 2; do
  for method in network geometric geometric network; do
    line=$(undemon-infer odometry "$seq" --method $method --out "$work/$method" 2>&1 | grep '^odometry: .*frames/s')
    echo "round $round  $method  $(echo "$line" | grep -o '[0-9.]* frames/s')"
  done
done
echo "load average at end: $(cut -d' ' -f1-3 /proc/loadavg)"
