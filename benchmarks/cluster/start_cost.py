"""Where the fixed start of an ``undemon-infer depth --ray`` run goes, one part at a time, in fresh
processes: ``import ray`` with Ray Data (what the command and every actor's worker process import),
the runtime's import, and one actor's model load (``DepthActor``: the bundled model, 1 thread).

    python benchmarks/cluster/start_cost.py [--repeats 3]

Each part is timed in a new Python process (nothing cached in memory by an earlier import but the
OS's file cache); the raw output goes to benchmarks/cluster/start-<YYYY-MM-DD-HHMM>.txt (never
overwritten) with the CPU (lscpu) and the load (uptime).
"""

from __future__ import annotations

import argparse
import datetime
import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
PROBE = r"""
import time
t0 = time.perf_counter()
import ray, ray.data
t1 = time.perf_counter()
from undemon.runtime.cluster import DepthActor, DepthTask
t2 = time.perf_counter()
actor = DepthActor(DepthTask(out_dir="/tmp/undemon-start-cost", save=("npy",)))
t3 = time.perf_counter()
assert actor.problem is None, actor.problem
print(f"import ray + ray.data {t1 - t0:.2f} s, import the runtime {t2 - t1:.2f} s, model load {t3 - t2:.2f} s "
      f"({actor.describe})")
"""


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    opts = parser.parse_args()
    stamp = datetime.datetime.now().strftime("%Y-%m-%d-%H%M")
    lines = [f"# the parts of a --ray run's start, {stamp}",
             f"command: python benchmarks/cluster/start_cost.py --repeats {opts.repeats}"]
    cpu = subprocess.run(["lscpu"], capture_output=True, text=True).stdout.splitlines()
    lines += [f"lscpu: {ln}" for ln in cpu if ln.split(":")[0].strip() in ("Model name", "CPU family", "CPU(s)")]
    lines.append(f"uptime (before): {subprocess.run(['uptime'], capture_output=True, text=True).stdout.strip()}")
    for _ in range(opts.repeats):
        res = subprocess.run([sys.executable, "-c", PROBE], capture_output=True, text=True)
        lines.append(res.stdout.strip() if res.returncode == 0 else f"failed: {res.stderr.strip().splitlines()[-1]}")
    lines.append(f"uptime (after): {subprocess.run(['uptime'], capture_output=True, text=True).stdout.strip()}")
    path = HERE / f"start-{stamp}.txt"
    with open(path, "x", encoding="utf-8") as f:
        f.write("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
