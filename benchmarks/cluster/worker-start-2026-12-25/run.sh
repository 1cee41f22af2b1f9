#!/usr/bin/env bash
# Does a Ray Data job's first row come sooner when the cluster's workers preload the runtime
# (RAY_preload_python_modules at ray start), or when the driver imports Ray Data after ray.init?
# Four clusters in turn (without, with, with, without the preload), each: a warm-up job, then
# probe.py in the orders A B B A or B A A B. Raw output: worker-start-<date>.txt beside this script.
#   Usage: run.sh [PID]   (PID: a process whose group is paused meanwhile, e.g. a training run)
set -uo pipefail
here=$(cd "$(dirname "$0")" && pwd); out=$here/worker-start-$(date -u +%Y-%m-%d-%H%M).txt
preload=ray.data,undemon.runtime.cluster,undemon.runtime.bundle,undemon.runtime.depth,undemon.runtime.input_batch
{
  echo "# Ray Data job start with and without the workers' preload, $(date -u +%FT%TZ)"
  echo "command: benchmarks/cluster/worker-start-2026-12-25/run.sh ${1:-}"
  lscpu | grep -E "^Model name|^CPU family|^CPU\(s\)" | sed 's/^/lscpu: /'
  python -c "import ray, sys; print('python', sys.version.split()[0], 'ray', ray.__version__)"
  echo "undemon at $(git -C "$here" rev-parse --short HEAD)"
} > "$out"
[ -z "${1:-}" ] || { pg=$(ps -o pgid= -p "$1" | tr -d ' '); kill -STOP -- -"$pg"; echo "paused: process group $pg" >> "$out"; }
block() {  # PRELOAD(0|1) ORDER...
  local pre=$1; shift; local d; d=$(mktemp -d /tmp/urw.XXXX)
  python -c "import secrets; print(secrets.token_hex(32))" > "$d/token"
  local env=(RAY_AUTH_TOKEN_PATH="$d/token" RAY_USAGE_STATS_ENABLED=0)
  local mods=(); [ "$pre" = 1 ] && mods=(RAY_preload_python_modules="$preload")
  echo "cluster: ${mods[*]} ray start --head --port=6400 --num-cpus=2 --include-dashboard=false" >> "$out"
  env "${env[@]}" "${mods[@]}" ray start --head --port=6400 --num-cpus=2 --include-dashboard=false --temp-dir="$d" \
    --disable-usage-stats --object-store-memory=$((300 << 20)) > "$d/start.log" 2>&1 || { tail -3 "$d/start.log" >> "$out"; return; }
  for o in warm-up "$@"; do
    line=$(env "${env[@]}" RAY_ADDRESS=127.0.0.1:6400 timeout 60 python "$here/probe.py" "${o/warm-up/A}" 2> /dev/null)
    [ "$o" = warm-up ] || echo "  preload $pre $line" >> "$out"
  done
  env "${env[@]}" ray stop --force > /dev/null 2>&1; rm -rf "$d"
}
block 0 A B B A; block 1 B A A B; block 1 A B B A; block 0 B A A B
[ -z "${1:-}" ] || { kill -CONT -- -"$pg"; echo "resumed: process group $pg" >> "$out"; }
echo "raw output: $out"
