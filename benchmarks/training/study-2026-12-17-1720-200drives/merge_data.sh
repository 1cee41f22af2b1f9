#!/usr/bin/env bash
# /work/data10/synth: the close study's 100 drives (/work/data7/synth: its drives, val and test drives and splits)
# + 100 new drives of seed 3 as train-close draws them (/work/data9/new: undemon-synth --preset train-close --seed 3,
# finished by render_drives.py) as 0200-0299; splits: data7's + frames 1-98 of each new drive. Symlinks, no copies.
# As the width-200 study's merge_data.sh, with the close drives.
set -euo pipefail
src=/work/data7/synth; new=/work/data9/new; out=/work/data10/synth
rm -rf $out; mkdir -p $out/2000_01_01 $out/splits $out/poses
cmp $src/2000_01_01/calib_cam_to_cam.txt $new/2000_01_01/calib_cam_to_cam.txt
cmp $src/2000_01_01/calib_velo_to_cam.txt $new/2000_01_01/calib_velo_to_cam.txt
cp $src/2000_01_01/calib_*.txt $out/2000_01_01/
for d in $src/2000_01_01/*_drive_*_sync; do ln -s "$(readlink -f $d)" $out/2000_01_01/$(basename $d); done
cp $src/splits/val_files*.txt $src/splits/test_files*.txt $out/splits/
cp $src/splits/train_files.txt $out/splits/train_files.txt
for i in $(seq 0 99); do
  n=$(printf "%04d" $i); m=$(printf "%04d" $((200 + i)))
  d=$new/2000_01_01/2000_01_01_drive_${n}_sync
  [ $(ls $d/image_02/data | wc -l) = 100 ] && [ $(ls $d/image_03/data | wc -l) = 100 ] && [ -f $d/poses.txt ] \
    || { echo "drive $n incomplete"; exit 1; }
  [ -e $out/2000_01_01/2000_01_01_drive_${m}_sync ] && { echo "drive $m taken"; exit 1; }
  ln -s $d $out/2000_01_01/2000_01_01_drive_${m}_sync
  for f in $(seq 1 98); do echo "2000_01_01/2000_01_01_drive_${m}_sync $f l"; done >> $out/splits/train_files.txt
done
cp $out/splits/train_files.txt $out/splits/train_files_all.txt
# poses/NN.txt (for the pose baselines; training does not read them): each drive's own poses.txt, in drive order
i=0; for d in $(ls $out/2000_01_01 | grep drive); do ln -s $out/2000_01_01/$d/poses.txt $out/poses/$(printf %02d $i).txt; i=$((i + 1)); done
wc -l $out/splits/*.txt
