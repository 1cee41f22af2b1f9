#!/usr/bin/env bash
# Every odometry method on a real KITTI odometry grey drive (51 frames) and on samples/sequence, with the real CLI.
# Usage: real_and_sample.sh REAL_DRIVE_DIR OUT_DIR   (REAL_DRIVE_DIR: image_0/, poses.txt; camera flags below)
# The drive is linked as real_drive/ in a scratch folder, so the outputs name it so. MODEL=DIR: a model folder to run
# instead of the bundled one.
set -euo pipefail
real=$(cd "$1" && pwd); out=$(mkdir -p "$2" && cd "$2" && pwd); repo=$(cd "$(dirname "$0")/../.." && pwd)
model=(); [ -z "${MODEL:-}" ] || model=(--model "$(cd "$MODEL" && pwd)")
work=$(mktemp -d); trap 'rm -rf "$work"' EXIT
ln -s "$real" "$work/real_drive"; ln -s "$repo/samples/sequence" "$work/sequence"; cd "$work"
cam="--fx 718.856 --cx 607.1928 --cy 185.2157"   # the drive's rig; the depth model's own baseline gives the scale
run() { local name=$1; shift; echo "\$ $*" > "$out/$name.txt"; "$@" >> "$out/$name.txt" 2>&1; }
for method in network auto geometric; do
  run "real_$method" undemon-infer odometry real_drive/image_0 --gt real_drive/poses.txt $cam --method $method "${model[@]}" --out "real_$method"
  run "real_${method}_pose" undemon-eval pose --gt real_drive/poses.txt --pred "real_$method/poses_kitti.txt" --snippet 3 \
    --json "$out/real_${method}_pose.json"
  run "sample_$method" undemon-infer odometry sequence --gt sequence/poses_gt.txt --method $method "${model[@]}" --out "sample_$method"
  run "sample_${method}_pose" undemon-eval pose --gt sequence/poses_gt.txt --pred "sample_$method/poses_kitti.txt" \
    --snippet 3 --json "$out/sample_${method}_pose.json"
done
run real_plot undemon-eval pose --gt real_drive/poses.txt --gt real_drive/poses.txt --gt real_drive/poses.txt \
  --pred real_network/poses_kitti.txt --pred real_auto/poses_kitti.txt --pred real_geometric/poses_kitti.txt \
  --seq network --seq auto --seq geometric --snippet 3 --plot "$out/real_drive_trajectories.png"
echo "wrote $out"
