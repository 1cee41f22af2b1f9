#!/usr/bin/env bash
# replicate4's two candidates (README.txt, planned 12:25Z; NAME=replicate5: that run's), once its final exists:
# the mean of its steps 16000, 18000 and 20000 (python -m undemon.train.average) scored by score.sh into track/, and both candidates measured
# by benchmarks/ship_check.sh (int8 calibrated on CALIB) into ship-check-NAME/{final,mean-16000-20000}/.
#   Usage: check_replicate4.sh RUNS SHIP   (RUNS: the runs folder; SHIP: a folder for the model folders;
#   REAL, DATA as score.sh; WORK, CALIB, SYNTH as ship_check.sh)
set -euo pipefail
st=$(cd "$(dirname "$0")" && pwd); repo=$(cd "$st/../../.." && pwd); runs=${1:?RUNS}; ship=${2:?SHIP}
name=${NAME:-replicate4}; run=$runs/$name; mean=$runs/$name-mean-16000-20000.pt
until [ -f "$run/step_0020000.pt" ]; do sleep 60; done
[ -f "$mean" ] || python -m undemon.train.average "$mean" "$run"/step_00{16,18,20}000.pt
"$repo/benchmarks/training/study-2026-12-24-resolution/score.sh" "$mean" "$st/track/mean-$name-16000-20000" &
for spec in final="$run/step_0020000.pt" mean-16000-20000="$mean"; do  # side by side, each mostly on one core
  kind=${spec%%=*}
  "$repo/benchmarks/ship_check.sh" "${spec#*=}" "$ship/$name-$kind" "$st/ship-check-$name/$kind" &
done
wait
