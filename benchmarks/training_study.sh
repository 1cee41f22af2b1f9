#!/usr/bin/env bash
# One side-by-side run of the training recipe study: every arm starts at the same moment, on one
# thread, from the same data, and trains the same number of steps (an arm's ARGS may give its own
# --steps, e.g. a larger batch at fewer steps for the same images); the arms share the CPU
# equally, so their speeds compare within this run (compare arms of one run, never across runs).
# Steps rather than minutes: on a machine shared with other work the steps an arm gets in a given
# wall clock vary with the load; its images/s in the log give the cost of each recipe.
#
#   benchmarks/training_study.sh NAME DATA STEPS ARM=ARGS [ARM=ARGS ...]
#
# e.g. benchmarks/training_study.sh lr data/synth 600 "lr1e-4=--lr 1e-4" "lr1e-3=--lr 1e-3"
#
# Every arm: `undemon-train` from random weights, DispNet at 1/4 width, PoseNet full width,
# 128x256, batch 4, constant learning rate (benchmarks/training/study.toml: no halvings inside
# so short a run), validation every 50 steps on the data's val drive, then the ARGS of the arm
# (later options win). STUDY_CONFIG replaces study.toml, e.g. to keep the halvings in a run that
# goes on after the study (--resume). Each arm's last.pt stays in $STUDY_RUNS (default /tmp/undemon-study) for
# an export and a held-out evaluation.
# Raw logs and each arm's log.jsonl go to benchmarks/training/study-DATE-TIME-NAME/ (never
# overwritten); `python benchmarks/training_study_table.py` builds the table from all of them.
set -euo pipefail
name=${1:?NAME}; data=${2:?DATA}; steps=${3:?STEPS}; shift 3
here=$(cd "$(dirname "$0")" && pwd)
stamp=$(date -u +%Y-%m-%d-%H%M)
out="$here/training/study-$stamp-$name"
runs=${STUDY_RUNS:-/tmp/undemon-study}/$stamp-$name
config=${STUDY_CONFIG:-$here/training/study.toml}
mkdir -p "$out" "$runs"
{
  echo "date: $(date -u +%Y-%m-%dT%H:%M:%SZ)"
  echo "cpu: $(lscpu | sed -n 's/^Model name: *//p') ($(nproc) cores)"
  echo "commit: $(git -C "$here/.." rev-parse HEAD)"
  echo "data: $data"
  echo "config: $config"
  echo "steps per arm: $steps (unless the arm says otherwise), side by side, one thread each"
} > "$out/README.txt"
pids=()
for arm in "$@"; do
  label=${arm%%=*}; args=${arm#*=}
  # shellcheck disable=SC2086
  cmd=(undemon-train --data "$data" --out "$runs/$label" --config "$config"
       --height 128 --width 256 --width-mult 0.25 --pose-width-mult 1.0 --batch-size 4 --steps "$steps"
       --threads 1 --compile-loss --log-every 25 --val-every 50 --checkpoint-every 100000 $args)
  echo "arm $label: ${cmd[*]}" >> "$out/README.txt"
  "${cmd[@]}" > "$out/$label.log" 2>&1 &
  pids+=($!)
done
status=0
for pid in "${pids[@]}"; do wait "$pid" || status=1; done
for arm in "$@"; do
  label=${arm%%=*}
  cp "$runs/$label/log.jsonl" "$out/$label.log.jsonl" 2>/dev/null || true
done
echo "finished: $(date -u +%Y-%m-%dT%H:%M:%SZ) (exit $status)" >> "$out/README.txt"
exit $status
