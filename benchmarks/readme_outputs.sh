#!/usr/bin/env bash
# The README's quoted outputs of the bundled model, into benchmarks/readme_outputs-DATE-TIME.txt (never overwritten): benchmarks/readme_outputs.sh
set -uo pipefail
cd "$(dirname "$0")/.."; root=$(pwd)
stamp=$(date -u +%Y-%m-%d-%H%M)
f=benchmarks/readme_outputs-$stamp.txt
tmp=$(mktemp -d)
{
echo "# README sample outputs, $(date -u '+%Y-%m-%d %H:%M') UTC, $(lscpu | sed -n 's/^Model name: *//p'), $(nproc) cores, the bundled model"
echo '$ undemon-infer depth samples/street.png --out out/'
(cd $tmp && undemon-infer depth $root/samples/street.png --out out/ 2>&1 | grep -v "^depth: [0-9]*/" )
echo
echo '$ undemon-infer odometry samples/sequence --gt samples/sequence/poses_gt.txt --out odo/   (its progress lines on stderr left out)'
(cd $tmp && undemon-infer odometry $root/samples/sequence --gt $root/samples/sequence/poses_gt.txt --out odo/ 2>&1 | grep -v "^odometry: [0-9]*/")
echo '$ python -c "...speed_variation(read_kitti_poses(F))..." for F = samples/sequence/poses_gt.txt, odo/poses_kitti.txt   (std / mean of the per-frame steps)'
(cd $tmp && python -c "
from undemon.eval.pose_metrics import speed_variation
from undemon.formats.poses import read_kitti_poses
for f in ['$root/samples/sequence/poses_gt.txt', 'odo/poses_kitti.txt']:
    print(f'{f}: steps vary by {100 * speed_variation(read_kitti_poses(f)):.1f}%')")
echo
echo '$ undemon-eval pose --gt samples/sequence/poses_gt.txt --seq-dir samples/sequence --snippet 3   (its progress lines on stderr left out)'
undemon-eval pose --gt samples/sequence/poses_gt.txt --seq-dir samples/sequence --snippet 3 2>&1 | grep -v "^odometry: [0-9]*/"
echo
echo '$ python benchmarks/sample_accuracy.py --disp-png docs/images/street_disp.png'
python benchmarks/sample_accuracy.py --disp-png docs/images/street_disp.png 2>&1
} > $f
cp $tmp/odo/trajectory.png docs/images/sample_trajectory.png
sed -i "s#$root/##g; s#$tmp/##g" $f
echo $f
