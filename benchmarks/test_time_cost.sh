#!/usr/bin/env bash
# Cost of test-time averaging: undemon-infer depth and odometry on one sequence folder, one run and
# averaged, in the order A B B A (twice), each printing its own timing line. Pause other work first.
#   benchmarks/test_time_cost.sh SEQ_DIR OUT_FILE
set -euo pipefail
seq=$1; out=$2
[ -e "$out" ] && { echo "$out exists: name a new file" >&2; exit 2; }
tmp=$(mktemp -d)
{ date -u +%FT%TZ; lscpu | grep "Model name"; nproc; git -C "$(dirname "$0")/.." rev-parse --short HEAD; } > "$out"
for round in 1 2; do
  for flags in "" "--mirror-average" "--mirror-average" ""; do
    echo "\$ undemon-infer depth $seq/image_2 --save npy $flags" >> "$out"
    undemon-infer depth "$seq/image_2" --out "$tmp/d" --save npy $flags 2>/dev/null | tail -1 >> "$out"
    rm -rf "$tmp/d"
  done
  for flags in "" "--mirror-average --both-directions" "--mirror-average --both-directions" ""; do
    echo "\$ undemon-infer odometry $seq $flags" >> "$out"
    undemon-infer odometry "$seq" --out "$tmp/o" $flags 2>/dev/null | tail -1 >> "$out"
    rm -rf "$tmp/o"
  done
done
rm -rf "$tmp"
cat "$out"
