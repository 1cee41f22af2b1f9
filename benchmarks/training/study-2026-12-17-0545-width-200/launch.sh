#!/usr/bin/env bash
# wait for the generator, merge /work/data8/synth, start both arms so that they stop near 07:40
set -uo pipefail
st=/work/main/benchmarks/training/study-2026-12-17-0545-width-200


bash $st/merge_data.sh > /work/runs/s7/merge.out 2>&1 || { echo "merge failed" >> $st/events.txt; exit 1; }
end=$(date -u -d "2026-12-17 07:40:00" +%s); now=$(date -u +%s)
budget=$(( (end - now) / 60 - 2 ))
cd /work/main
common=(--data /work/data8/synth --init /work/runs/s7/composite.pt --config $st/study.toml --lr 1e-4 --threads 1 --compile-loss --log-every 50 --val-every 500 --checkpoint-every 500 --colour-augment wide --batch-size 4 --time-budget $budget)
echo "q200 and h200 started $(date -u +%H:%M:%S) with --time-budget $budget" >> $st/events.txt
nice -n 5 /work/gen-wt-bin/undemon-train "${common[@]}" --out /work/runs/s7/q200/run --steps 9000 > /work/runs/s7/q200.log 2>&1 &
echo $! > /work/runs/s7/q200.pid
nice -n 5 /work/gen-wt-bin/undemon-train "${common[@]}" --width-mult 0.5 --out /work/runs/s7/h200/run --steps 7700 > /work/runs/s7/h200.log 2>&1 &
echo $! > /work/runs/s7/h200.pid
wait
echo "both arms ended $(date -u +%H:%M:%S)" >> $st/events.txt
