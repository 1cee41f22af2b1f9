#!/usr/bin/env bash
# the second candidate: the plain mean of the final and the bundled model (both networks), scored by score.sh
#   mean_candidate.sh   (REAL_ROOT: the real KITTI frame's folder, 3D-object layout)
set -euo pipefail
. /work/venv/bin/activate
st=$(cd "$(dirname "$0")" && pwd); r=/work/runs/d200
cd /work/main
python $st/../study-2026-12-17-1500-soup2/bundle_checkpoint.py models/default $r/final/d200-final.pt $r/final/bundled.pt \
  > $st/mean.bundle.txt 2>&1
python -m undemon.train.average $r/final/d200-mean.pt $r/final/bundled.pt $r/final/d200-final.pt \
  2>&1 | sed "s|$r|/work/runs/d200|g" > $st/mean.average.txt
bash $st/score.sh $r/final/d200-mean.pt $r/eval/d200-mean.eval
echo "d200-mean evaluated $(date -u +%H:%M:%S)" >> $st/events.txt
