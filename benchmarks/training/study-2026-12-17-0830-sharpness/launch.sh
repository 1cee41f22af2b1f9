#!/usr/bin/env bash
# wait for the data (/work/runs/s8/make_data.sh), then start both arms so that they stop near 10:10
set -uo pipefail
st=/work/main/benchmarks/training/study-2026-12-17-0830-sharpness
while ! grep -q "data done" /work/runs/s8/make_data.log; do
  pgrep -f make_data.sh > /dev/null || { echo "data script ended without finishing" >> $st/events.txt; exit 1; }
  sleep 10
done
echo "data ready $(date -u +%H:%M:%S)" >> $st/events.txt
end=$(date -u -d "2026-12-17 10:10:00" +%s); now=$(date -u +%s)
budget=$(( (end - now) / 60 - 2 ))
cd /work/main
common=(--data /work/data6/synth --init models/default --config $st/study.toml --lr 1e-4 --threads 1 --compile-loss --log-every 50 --val-every 500 --checkpoint-every 500 --colour-augment wide --batch-size 4 --steps 10000 --time-budget $budget)
echo "c-wide and s-wide started $(date -u +%H:%M:%S) with --time-budget $budget" >> $st/events.txt
nice -n 5 /work/gen-wt-bin/undemon-train "${common[@]}" --out /work/runs/s8/c-wide/run > /work/runs/s8/c-wide.log 2>&1 &
echo $! > /work/runs/s8/c-wide.pid
nice -n 5 /work/gen-wt-bin/undemon-train "${common[@]}" --sharpness-augment --out /work/runs/s8/s-wide/run > /work/runs/s8/s-wide.log 2>&1 &
echo $! > /work/runs/s8/s-wide.pid
wait
echo "both arms ended $(date -u +%H:%M:%S)" >> $st/events.txt
