#!/usr/bin/env bash
. /work/venv/bin/activate
export REAL_ROOT=${REAL_ROOT:?the folder of the real KITTI frame in the 3D-object layout}
st=/work/main/benchmarks/training/study-2026-12-17-0830-sharpness
while pgrep -f "s8/s-wide/run" > /dev/null; do
  bash $st/track.sh s-wide /work/runs/s8/s-wide/run /work/runs/s8/track
  sleep 120
done
