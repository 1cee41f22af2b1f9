"""Where the seconds of one ``undemon-infer depth --ray`` run go: a timeline of the command and of
each actor, against a local run of the same images in the same run.

    python benchmarks/cluster/timeline.py [--images 1000] [--runs 2] [--pause PID]

Starts a Ray cluster on this machine as ``bench_ray.py`` does (one CPU per core, no dashboard),
makes (or reuses) its images, and runs, ``--runs`` times in the order L R R L ..., the local
command (L) and the ``--ray`` command with 2 actors of 1 thread (R) in a child process of this
script. The child runs the CLI's own ``main`` after recording when it started; in R the actor
class is the runtime's ``DepthActor`` with a clock around its model load and each call (written
to a trace file per run, one line per event). What each R run prints, seconds from the child's
process start (the command's own start, Python's start not included; it is logged apart):
the command's imports done, the cluster connected, each actor's worker process start (to 10 ms),
model load (start, end), first call's start and last call's end, and the command's end; and the
sums that say where the run's time against the local run went: the actors' start (until both run), their calls,
their idle tail (one actor done, the other still busy); and the CPU seconds the command used
itself, and those of the cluster's processes that outlive the run (raylet, GCS and Ray's other
helpers; read from /proc before and after). The raw output goes to
``benchmarks/cluster/timeline-<YYYY-MM-DD-HHMM>.txt`` (never overwritten).
"""

from __future__ import annotations

import argparse
import datetime
import json
import os
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

CHILD = r"""
import json, os, sys, time
t0 = time.time()
trace = sys.argv[1]
def mark(event, **kw):
    with open(trace, "a", encoding="utf-8") as f:
        f.write(json.dumps({"t": time.time(), "pid": os.getpid(), "event": event, **kw}) + "\n")
mark("child start", python_start=t0)
from undemon.cli.infer import main
import undemon.runtime.cluster as cluster
mark("imports done")
if "--ray" in sys.argv:
    base = cluster.DepthActor
    class TracedActor(base):
        def __init__(self, task):
            ticks = int(open(f"/proc/{os.getpid()}/stat").read().rsplit(")", 1)[1].split()[19])
            up = float(open("/proc/uptime").read().split()[0])  # seconds since boot, to 10 ms
            mark("actor load start", process_start=time.time() - up + ticks / os.sysconf("SC_CLK_TCK"))
            super().__init__(task)
            mark("actor load end")
        def __call__(self, batch):
            mark("call start", n=batch.num_rows)
            out = super().__call__(batch)
            mark("call end", n=batch.num_rows)
            return out
    TracedActor.__module__ = "__main__"
    cluster.DepthActor = TracedActor
    connect = cluster.connect
    def traced_connect(address):
        c = connect(address)
        mark("connected")
        return c
    cluster.connect = traced_connect
try:
    main(sys.argv[2:], standalone_mode=False)
finally:
    times = os.times()
    mark("command end", cpu_s=times.user + times.system)
"""


def cpu_seconds(pids: list[int]) -> dict[str, float]:
    """CPU seconds (user + system) so far of each process of ``pids``, summed by command name."""
    tick = os.sysconf("SC_CLK_TCK")
    out: dict[str, float] = {}
    for pid in pids:
        try:
            stat = Path(f"/proc/{pid}/stat").read_text()
        except OSError:
            continue
        name = stat[stat.index("(") + 1: stat.rindex(")")]
        fields = stat.rsplit(")", 1)[1].split()
        out[name] = out.get(name, 0.0) + (int(fields[11]) + int(fields[12])) / tick
    return out


def events(trace: Path) -> list[dict]:
    """The trace file's events, in time order."""
    rows = [json.loads(line) for line in trace.read_text(encoding="utf-8").splitlines() if line.strip()]
    return sorted(rows, key=lambda r: r["t"])


def summarise(rows: list[dict], launched: float) -> list[str]:
    """The timeline's lines: seconds from the child's start, per driver event and per actor."""
    driver = rows[0]["pid"]
    t0 = rows[0]["t"]
    lines = [f"  python start to child start {t0 - launched:.2f} s (interpreter start, not the command's)"]
    for r in rows:
        if r["pid"] == driver:
            lines.append(f"  {r['t'] - t0:6.2f} s  command: {r['event']}")
    actors = sorted({r["pid"] for r in rows if r["pid"] != driver})
    ends, starts, busy = [], [], 0.0
    for pid in actors:
        mine = [r for r in rows if r["pid"] == pid]
        def get(event: str, mine: list[dict] = mine) -> list[float]:
            return [r["t"] for r in mine if r["event"] == event]
        calls = list(zip(get("call start"), get("call end")))
        busy += sum(b - a for a, b in calls)
        starts.append(calls[0][0] if calls else float("nan"))
        ends.append(calls[-1][1] if calls else float("nan"))
        load = get("actor load start")[:1] + get("actor load end")[:1]
        born = next(r["process_start"] for r in mine if r["event"] == "actor load start")
        lines.append(f"  actor {pid}: process start {born - t0:.2f} s, model load {load[0] - t0:.2f}-{load[1] - t0:.2f} s, "
                     f"calls {len(calls)} "
                     f"({sum(r.get('n', 0) for r in mine if r['event'] == 'call end')} inputs), first call "
                     f"{starts[-1] - t0:.2f} s, last call end {ends[-1] - t0:.2f} s, in calls {sum(b - a for a, b in calls):.2f} s")
    end = [r["t"] for r in rows if r["event"] == "command end"][-1]
    if actors:
        lines.append(f"  sums: until every actor calls {max(starts) - t0:.2f} s; actors in calls {busy:.2f} s "
                     f"(mean {busy / len(actors):.2f} s); idle tail {max(ends) - min(ends):.2f} s; after the last "
                     f"call {end - max(ends):.2f} s; the command {end - t0:.2f} s")
    else:
        lines.append(f"  the command {end - t0:.2f} s")
    return lines


def main() -> None:
    import bench_ray

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--images", type=int, default=1000)
    parser.add_argument("--runs", type=int, default=2)
    parser.add_argument("--work", type=Path, default=Path("/tmp/undemon-bench-ray"))
    parser.add_argument("--pause", type=int, default=None)
    opts = parser.parse_args()
    stamp = datetime.datetime.now().strftime("%Y-%m-%d-%H%M")
    log = bench_ray.Log(HERE / f"timeline-{stamp}.txt")
    log(f"# the timeline of undemon-infer depth --ray against a local run, {opts.images} images 1242x375, {stamp}")
    log(f"command: python benchmarks/cluster/timeline.py {' '.join(sys.argv[1:])}")
    bench_ray.machine(log)
    images = opts.work / "images"
    bench_ray.make_images(images, opts.images)
    folder, env = bench_ray.cluster_folder("urt")
    with bench_ray.Paused(opts.pause, log):
        bench_ray.load(log, "before")
        try:
            address = bench_ray.start_cluster(folder, env)
            log(f"cluster: ray start --head --port={address.rsplit(':', 1)[1]} --num-cpus={os.cpu_count()} (not timed)")
            plan = (["L", "R", "R", "L"] * opts.runs)[: 2 * opts.runs]
            plan = ["R"] + plan  # the first --ray run on a new cluster: logged, not compared
            for i, kind in enumerate(plan):
                out = opts.work / f"out_timeline_{i}"
                subprocess.run(["rm", "-rf", str(out)], check=True)
                trace = opts.work / f"trace_{i}.jsonl"
                trace.unlink(missing_ok=True)
                args = ["depth", str(images), "--out", str(out)] + (["--ray", address] if kind == "R" else [])
                before = cpu_seconds(bench_ray.cluster_pids(folder))
                launched = time.time()
                res = subprocess.run([sys.executable, "-c", CHILD, str(trace), *args], env=env,
                                     capture_output=True, text=True)
                wall = time.time() - launched
                after = cpu_seconds(bench_ray.cluster_pids(folder))
                label = "first --ray run (warm-up)" if i == 0 else ("local" if kind == "L" else "--ray 2 actors x 1 thread")
                log(f"{label}: {wall:.2f} s wall, {opts.images / wall:.1f} images/s, exit {res.returncode}: "
                    f"{(res.stdout.strip().splitlines() or [''])[-1]}")
                rows = events(trace)
                for line in summarise(rows, launched):
                    log(line)
                used = {k: v - before.get(k, 0.0) for k, v in after.items() if v - before.get(k, 0.0) >= 0.05}
                log(f"  CPU seconds: the command {rows[-1].get('cpu_s', float('nan')):.2f}; the cluster's long-lived "
                    f"processes during the run (the actors' workers, which end with the run, not counted): "
                    + ", ".join(f"{k} {v:.2f}" for k, v in sorted(used.items(), key=lambda kv: -kv[1])))
        finally:
            bench_ray.stop_cluster(folder)
            bench_ray.load(log, "after")
    log(f"raw output: benchmarks/cluster/{log.path.name}")


if __name__ == "__main__":
    main()
