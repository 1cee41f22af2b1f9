#!/usr/bin/env bash
# every 1000-step checkpoint of both arms: fp32 export, held-out depth, the pose step line (unseen + held-out drives), the real frame
# REAL_ROOT: the folder of the real KITTI frame in the 3D-object layout (image_2, velodyne, calib)
set -u
cd /work/main
while true; do
  for arm in q200 h200; do
    for ck in /work/runs/s7/$arm/run/step_*000.pt; do
      [ -f "$ck" ] || continue
      s=$(basename $ck .pt); o=/work/runs/s7/track/$arm-$s
      [ -f $o/done ] && continue
      mkdir -p $o
      nice -n 15 undemon-export $ck --out $o/model > $o/export.txt 2>&1 || continue
      nice -n 15 undemon-eval depth --data /work/data4/heldout --split /work/data4/heldout/eval_frames.txt --model $o/model --gt-source png --json $o/depth_heldout.json > $o/depth_heldout.txt 2>&1
      nice -n 15 python benchmarks/pose_generalisation.py --model $o/model --set unseen=/work/data5/synth:24,25 \
        --set heldout=/work/data4/heldout:00,01,02 --out $o/pose.json > $o/pose.txt 2>&1
      nice -n 15 python benchmarks/real_frame.py "$REAL_ROOT" 000008 --model $o/model --out $o/real_kitti_000008 > $o/real_stdout.txt 2>&1
      rm -f $o/real_kitti_000008.png; date -u +%FT%TZ > $o/done
    done
  done
  [ -f /work/runs/s7/stop_track ] && exit 0
  sleep 120
done
