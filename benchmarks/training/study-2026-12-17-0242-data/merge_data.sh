#!/usr/bin/env bash
# OUT (/work/data6/synth): SRC (data5) drives (symlinks) + the 76 new drives as 0100-0175; splits: data5's + frames 1-98 of each new drive
set -euo pipefail
src=${SRC:-/work/data5/synth}; new=${NEW:-/work/data6/new}; out=${OUT:-/work/data6/synth}
rm -rf $out; mkdir -p $out/2000_01_01 $out/splits $out/poses
cmp $src/2000_01_01/calib_cam_to_cam.txt $new/2000_01_01/calib_cam_to_cam.txt
cmp $src/2000_01_01/calib_velo_to_cam.txt $new/2000_01_01/calib_velo_to_cam.txt
cp $src/2000_01_01/calib_*.txt $out/2000_01_01/
for d in $src/2000_01_01/*_drive_*_sync; do ln -s $d $out/2000_01_01/; done
for f in $src/poses/*.txt; do ln -s $f $out/poses/; done
cp $src/splits/val_files*.txt $src/splits/test_files*.txt $out/splits/
cp $src/splits/train_files.txt $out/splits/train_files.txt
for i in $(seq 0 75); do
  n=$(printf "%04d" $i); m=$(printf "%04d" $((100 + i)))
  d=$new/2000_01_01/2000_01_01_drive_${n}_sync
  [ $(ls $d/image_02/data | wc -l) = 100 ] && [ $(ls $d/image_03/data | wc -l) = 100 ] || { echo "drive $n incomplete"; exit 1; }
  ln -s $d $out/2000_01_01/2000_01_01_drive_${m}_sync
  ln -s $new/poses/$(printf "%02d" $i).txt $out/poses/$((100 + i)).txt
  for f in $(seq 1 98); do echo "2000_01_01/2000_01_01_drive_${m}_sync $f l"; done >> $out/splits/train_files.txt
done
cp $out/splits/train_files.txt $out/splits/train_files_all.txt
wc -l $out/splits/*.txt
