#!/usr/bin/env bash
# one line per tracked checkpoint: held-out Abs Rel / d1, the held-out pose line and step r, the real frame (all, above / below the horizon)
#   track_table.sh TRACK_DIR   (track.sh's OUT)
for d in "${1:?TRACK_DIR}"/*/; do [ -f $d/done ] || continue
  echo "$(basename $d): heldout $(grep garg $d/depth_heldout.txt | awk '{print $4" / "$9}') | $(grep heldout $d/pose.txt | grep -o 'pred = [0-9.]* x true [+-][0-9.]* m, step r [0-9.]*') | real $(grep -o 'model:    abs_rel [0-9.]*' $d/real_kitti_000008.txt | awk '{print $3}') (above $(grep 'above the horizon' $d/real_kitti_000008.txt | grep -o 'abs_rel [0-9.]*' | awk '{print $2}'), below $(grep 'below the horizon' $d/real_kitti_000008.txt | grep -o 'abs_rel [0-9.]*' | awk '{print $2}'))"
done
