#!/usr/bin/env bash
# What the --ray command's own start costs before its actors run: on a Ray head started here
# (ray start --head, 2 CPUs, its own temp folder), a fresh Python times `import ray`,
# `ray.init(address="auto")` and `import ray.data`, three times; then whether an actor reuses the
# worker process of an earlier task (whose imports it would then find done).
#   Usage: driver_start.sh OUT.txt [PGID]   (PGID: one's own background job, stopped while this runs)
set -uo pipefail
out=${1:?OUT}; pg=${2:-}
[ -e "$out" ] && { echo "$out exists"; exit 1; }
[ -n "$pg" ] && { kill -STOP -- "-$pg"; trap 'kill -CONT -- "-$pg"' EXIT; }
tmp=$(mktemp -d /tmp/ray-start-XXXX)
{
  echo "date: $(date -u +%FT%TZ)"; echo "cpu: $(lscpu | sed -n 's/^Model name: *//p'), $(nproc) cores"
  echo "load before: $(uptime)"; [ -n "$pg" ] && echo "process group $pg (a training run of one's own) stopped while this ran"
  ray start --head --num-cpus 2 --include-dashboard false --temp-dir "$tmp" > /dev/null 2>&1
  for i in 1 2 3; do
    python -c "
import time; t0 = time.perf_counter()
import ray; t1 = time.perf_counter()
ray.init(address='auto', log_to_driver=False); t2 = time.perf_counter()
import ray.data; t3 = time.perf_counter()
print(f'run $i: import ray {t1 - t0:.2f} s, ray.init {t2 - t1:.2f} s, import ray.data {t3 - t2:.2f} s')" 2> /dev/null
  done
  python -c "
import os, sys, ray
ray.init(address='auto', log_to_driver=False)
@ray.remote(num_cpus=1)
def task():
    sys.modules.setdefault('marker_of_a_task', object()); return os.getpid()
@ray.remote(num_cpus=1)
class Actor:
    def where(self): return os.getpid(), 'marker_of_a_task' in sys.modules
tasks = set(ray.get([task.remote() for _ in range(4)]))
actors = ray.get([a.where.remote() for a in [Actor.remote() for _ in range(2)]])
print(f'task worker pids {sorted(tasks)}; actor pids and whether a task ran in their process: {actors}')" 2> /dev/null
  ray stop > /dev/null 2>&1
  echo "load after: $(uptime)"
} | tee "$out"
rm -rf "$tmp"
