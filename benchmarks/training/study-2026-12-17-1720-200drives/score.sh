#!/usr/bin/env bash
# one candidate checkpoint scored as the earlier studies' after.sh scripts scored theirs (fp32 export; held-out,
# heldout-wide and heldout-close depth and pose, the real frame, the pose step lines, samples/sequence), into OUT/
#   score.sh CKPT OUT   (REAL_ROOT: the real KITTI frame's folder, 3D-object layout)
set -uo pipefail
ck=${1:?CKPT}; ev=${2:?OUT}
export REAL_ROOT=${REAL_ROOT:?the folder of the real KITTI frame in the 3D-object layout}
here=$(cd "$(dirname "$0")" && pwd)
cd /work/main
mkdir -p "$ev"
benchmarks/training_study_eval.sh "$ck" "$ev" /work/data4 "$REAL_ROOT" 000008 > "$ev.evallog" 2>&1
python benchmarks/pose_generalisation.py --model "$ev/model" --set unseen=/work/data5/synth:24,25 \
  --set heldout=/work/data4/heldout:00,01,02 --out "$ev/pose_generalisation.json" > "$ev/pose_generalisation.txt" 2>&1
bash "$here/../study-2026-12-17-1130-close/close_eval.sh" "$ev/model" "${ev%.eval}.close" > /dev/null 2>&1
{ echo '$ undemon-eval pose --gt samples/sequence/poses_gt.txt --seq-dir samples/sequence --snippet 3 --model MODEL   (progress lines left out)'
  undemon-eval pose --gt samples/sequence/poses_gt.txt --seq-dir samples/sequence --snippet 3 --model "$ev/model" 2>&1 \
    | grep -v "^odometry: [0-9]*/"; } > "$ev/pose_samples_sequence.txt"
