#!/usr/bin/env bash
# the bundled model's held-out odometry with and without --centre-principal-point, alone and with the
# averaging flags, on the 3 held-out drives (seed 0) and the 12 of seed 1: undemon-eval pose --seq-dir
#   centring_check.sh MODEL OUT_JSON_DIR
set -uo pipefail
model=$1; out=$2
mkdir -p "$out"
for variant in ${VARIANTS:-plain centre both centre_both dirs centre_dirs}; do
  case $variant in
    plain) flags="";; centre) flags="--centre-principal-point";;
    both) flags="--mirror-average --both-directions";;
    centre_both) flags="--centre-principal-point --mirror-average --both-directions";;
    dirs) flags="--both-directions";; centre_dirs) flags="--centre-principal-point --both-directions";;
  esac
  for set in heldout:/work/data4/heldout:00,01,02 s1:/work/data11/heldout-s1:00,01,02,03,04,05,06,07,08,09,10,11; do
    name=${set%%:*}; rest=${set#*:}; root=${rest%%:*}; drives=${rest#*:}
    for d in ${drives//,/ }; do
      undemon-eval pose --gt $root/poses/$d.txt --seq-dir $root/sequences/$d --model "$model" --snippet 3 $flags \
        --json "$out/$variant-$name-$d.json" > /dev/null 2>&1 || echo "failed: $variant $name $d"
    done
  done
done
