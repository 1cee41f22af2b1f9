"""One Ray Data job's start, timed from this driver's start: the actors' worker processes start,
their actors' ``__init__`` (the runtime's imports and the bundled model's load) and the first row.

    python probe.py A|B     (RAY_ADDRESS: a running cluster)

A imports ``ray`` and ``ray.data`` before ``ray.init`` (as ``undemon.runtime.cluster.connect``
does); B imports ``ray.data`` after it, so the cluster starts the job's workers while the driver
still imports Ray Data. The job maps 64 rows by 2 actors of 1 CPU, batches of 4. Prints one line.
"""

import logging
import os
import sys
import time

t0 = time.time()
order = sys.argv[1]


def process_start(pid: int) -> float:
    """When process ``pid`` started (epoch seconds, to 10 ms: from /proc, not the 1 s btime)."""
    ticks = int(open(f"/proc/{pid}/stat").read().rsplit(")", 1)[1].split()[19])
    up = float(open("/proc/uptime").read().split()[0])
    return time.time() - up + ticks / os.sysconf("SC_CLK_TCK")


import ray  # noqa: E402

if order == "A":
    import ray.data
t_imports = time.time() - t0
ray.init(address="auto", log_to_driver=False, logging_level=logging.WARNING)
t_connected = time.time() - t0
import ray.data  # noqa: E402
from ray.data import ActorPoolStrategy  # noqa: E402

t_data = time.time() - t0
context = ray.data.DataContext.get_current()
context.enable_progress_bars = False
context.print_on_execution_start = False


class Actor:
    def __init__(self) -> None:
        self.init = time.time()
        self.preloaded = "undemon.runtime.depth" in sys.modules
        from undemon.runtime.bundle import ModelBundle

        ModelBundle.load(None, need=("disp",), threads=1)
        self.loaded, self.started = time.time(), process_start(os.getpid())

    def __call__(self, batch):
        import pyarrow as pa

        n = batch.num_rows
        return pa.table({"pid": [os.getpid()] * n, "started": [self.started] * n, "init": [self.init] * n,
                         "loaded": [self.loaded] * n, "preloaded": [self.preloaded] * n})


dataset = ray.data.from_items([{"i": i} for i in range(64)], override_num_blocks=8).map_batches(
    Actor, batch_size=4, compute=ActorPoolStrategy(size=2), num_cpus=1, batch_format="pyarrow")
actors, first = {}, None
for row in dataset.iter_rows():
    first = first or time.time() - t0
    actors.setdefault(row["pid"], (row["started"] - t0, row["init"] - t0, row["loaded"] - t0, row["preloaded"]))
print(f"order {order}: imports {t_imports:.2f} s, connected {t_connected:.2f} s, ray.data {t_data:.2f} s, first row "
      f"{first:.2f} s, end {time.time() - t0:.2f} s; " + "; ".join(
          f"actor process start {s:.2f} s, __init__ {i:.2f} s, model loaded {m:.2f} s, preloaded {p}"
          for s, i, m, p in actors.values()))
