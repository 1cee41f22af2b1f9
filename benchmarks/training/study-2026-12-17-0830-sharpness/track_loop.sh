#!/usr/bin/env bash
. /work/venv/bin/activate
export REAL_ROOT=/work/shared/real_kitti/object_training
st=/work/main/benchmarks/training/study-2026-12-17-0830-sharpness
while pgrep -f "s8/s-wide/run" > /dev/null; do
  bash $st/track.sh s-wide /work/runs/s8/s-wide/run /work/runs/s8/track
  sleep 120
done
