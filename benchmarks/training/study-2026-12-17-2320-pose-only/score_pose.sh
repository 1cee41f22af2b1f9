#!/usr/bin/env bash
# one candidate's PoseNet scored: fp32 export of the checkpoint (its DispNet is the bundled one, frozen), then
# pose_score.py on the 3 held-out drives, the 12 seed-1 held-out drives, heldout-wide, heldout-close and
# samples/sequence, one run and with both test-time flags; skips what is done
#   score_pose.sh CKPT OUT   (VARIANTS="one": the one-run scores only; default one and both)
set -uo pipefail
ck=${1:?CKPT}; o=${2:?OUT}
here=$(cd "$(dirname "$0")" && pwd)
cd /work/main
[ -f "$o/done" ] && exit 0
mkdir -p "$o"
if [ -d "$ck" ]; then model=$ck; else
  nice -n 15 undemon-export "$ck" --out "$o/model" > "$o/export.txt" 2>&1 || { echo "export failed: $ck"; exit 1; }
  model=$o/model
fi
variants=""; for v in ${VARIANTS:-one both}; do variants="$variants --variant $v"; done
nice -n 15 python "$here/pose_score.py" --model "$model" --json "$o/pose.json" $variants \
  --set heldout=/work/data4/heldout:00,01,02 --set heldout-s1=/work/data11/heldout-s1:00,01,02,03,04,05,06,07,08,09,10,11 \
  --set heldout-wide=/work/data4/heldout-wide:00,01 --set heldout-close=/work/data4/heldout-close:00,08,09 \
  --seq samples=samples/sequence:samples/sequence/poses_gt.txt --pool heldout --pool heldout-s1 > "$o/pose.txt" 2>&1 \
  && date -u +%FT%TZ > "$o/done"
