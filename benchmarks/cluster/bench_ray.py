"""undemon-infer depth on one machine, locally and with --ray on a local Ray cluster, on the same images.

    python benchmarks/cluster/bench_ray.py [--images 1000] [--work /tmp/undemon-bench-ray]

Makes N KITTI-size images (1242x375: samples/street.png shifted and mirrored, in --work, outside
the repository), starts a Ray cluster on this machine (ray start --head, its own folder and
token, one CPU per core, no dashboard), and times, in one run, the same command on the same
images: locally (A) and with --ray ADDRESS, 2 actors of 1 inference thread (B), in the order
A B B A; then 1 actor of 1 thread (C) against B again, C B B C; then 1 actor of 2 threads (D)
(--local-against-ray-only: the A B B A block alone, for long runs).
One --ray run of 50 images comes first, not timed with the rest (the cluster's first worker
processes import Ray Data and the runtime: its time is logged). Each run writes the default outputs
(npy, color) into a fresh folder; images/s is the images over the command's wall time (process
start, model load and, for --ray, the actors' start included) and, beside it, the command's own
summary line. The first --ray run's files are compared with the first local run's, byte for
byte. The raw output goes to benchmarks/cluster/<YYYY-MM-DD-HHMM>.txt (never overwritten) with
the CPU (lscpu), the command, the load before and after (uptime) and what else ran.

--pause PID stops the process group of PID (a background training run of one's own) with SIGSTOP
while the cluster starts and the commands are timed, and always resumes it (SIGCONT) afterwards,
also when the benchmark fails or is interrupted.
"""

from __future__ import annotations

import argparse
import datetime
import hashlib
import os
import secrets
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import cv2
import numpy as np

ROOT = Path(__file__).resolve().parents[2]
HERE = Path(__file__).resolve().parent
INFER = [sys.executable, "-m", "undemon.cli.infer", "depth"]
RAY = str(Path(sys.executable).parent / "ray")


class Log:
    """Lines to stdout and to the raw output file (created, never overwritten)."""

    def __init__(self, path: Path) -> None:
        self.path = path
        self.file = open(path, "x", encoding="utf-8")

    def __call__(self, text: str = "") -> None:
        print(text, flush=True)
        self.file.write(text + "\n")
        self.file.flush()


def shell(*cmd: str) -> str:
    return subprocess.run(cmd, capture_output=True, text=True).stdout.strip()


def machine(log: Log) -> None:
    cpu = [ln for ln in shell("lscpu").splitlines() if ln.split(":")[0].strip() in
           ("Model name", "CPU family", "Model", "CPU(s)", "Thread(s) per core", "Flags")]
    for line in cpu:
        log("lscpu: " + (line if not line.startswith("Flags") else line[:60] + " ..."))
    log(f"python {sys.version.split()[0]}, ray {shell(sys.executable, '-c', 'import ray; print(ray.__version__)')}, "
        f"undemon at {shell('git', '-C', str(ROOT), 'rev-parse', '--short', 'HEAD')}")


def load(log: Log, when: str) -> None:
    log(f"uptime ({when}): {shell('uptime')}")
    top = shell("ps", "-eo", "pid,ni,pcpu,etime,comm", "--sort=-pcpu").splitlines()[:6]
    for line in top:
        log(f"  ps ({when}): {line}")


def make_images(folder: Path, count: int) -> None:
    folder.mkdir(parents=True, exist_ok=True)
    street = cv2.imread(str(ROOT / "samples" / "street.png"))
    assert street.shape[:2] == (375, 1242), street.shape
    for i in range(count):
        path = folder / f"frame_{i:06d}.png"
        if not path.exists():
            image = np.roll(street, 7 * i, axis=1)
            cv2.imwrite(str(path), image[:, ::-1] if i % 2 else image)


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def cluster_pids(folder: Path) -> list[int]:
    """The processes whose command line names ``folder``, and their descendants."""
    children: dict[int, list[int]] = {}
    roots = []
    for proc in Path("/proc").glob("[0-9]*"):
        try:
            ppid = int((proc / "stat").read_text().rsplit(")", 1)[1].split()[1])
            cmdline = (proc / "cmdline").read_bytes().decode(errors="replace")
        except (OSError, ValueError, IndexError):
            continue
        children.setdefault(ppid, []).append(int(proc.name))
        if str(folder) in cmdline:
            roots.append(int(proc.name))
    found, todo = set(), roots
    while todo:
        pid = todo.pop()
        if pid not in found:
            found.add(pid)
            todo += children.get(pid, [])
    return sorted(found)


def stop_cluster(folder: Path) -> None:
    for sig in (signal.SIGTERM, signal.SIGKILL):
        for pid in cluster_pids(folder):
            try:
                os.kill(pid, sig)
            except ProcessLookupError:
                pass
        time.sleep(3)


def cluster_folder(prefix: str) -> tuple[Path, dict[str, str]]:
    """A new folder for a local Ray cluster (its temp dir and auth token) and the environment its commands run in."""
    folder = Path(tempfile.mkdtemp(prefix=prefix, dir="/tmp"))
    (folder / "token").write_text(secrets.token_hex(32) + "\n")
    env = {k: v for k, v in os.environ.items() if k != "RAY_ADDRESS"}
    env.update(RAY_AUTH_TOKEN_PATH=str(folder / "token"), RAY_USAGE_STATS_ENABLED="0")
    return folder, env


def start_cluster(folder: Path, env: dict[str, str]) -> str:
    """``ray start --head`` in ``folder``: one CPU per core, no dashboard; its address (127.0.0.1:PORT)."""
    port = free_port()
    subprocess.run([RAY, "start", "--head", f"--port={port}", f"--num-cpus={os.cpu_count()}",
                    "--include-dashboard=false", f"--temp-dir={folder}", "--disable-usage-stats",
                    f"--object-store-memory={500 << 20}"], env=env, check=True, capture_output=True)
    return f"127.0.0.1:{port}"


def digest(folder: Path) -> dict[str, str]:
    return {str(p.relative_to(folder)): hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(folder.rglob("*")) if p.is_file() and p.name != "manifest.parquet"}


def run(log: Log, label: str, args: list[str], images: Path, out: Path, env: dict[str, str], count: int) -> float:
    shutil.rmtree(out, ignore_errors=True)
    cmd = [*INFER, str(images), "--out", str(out), *args]
    start = time.perf_counter()
    res = subprocess.run(cmd, env=env, capture_output=True, text=True)
    seconds = time.perf_counter() - start
    summary = res.stdout.strip().splitlines()[-1] if res.stdout.strip() else ""
    log(f"{label}: {count / seconds:6.1f} images/s ({seconds:.1f} s wall, exit {res.returncode}): "
        f"undemon-infer depth IMAGES --out OUT {' '.join(args)}")
    log(f"    {summary}")
    if res.returncode != 0:
        log("    stderr: " + res.stderr[-2000:])
        raise SystemExit(f"{label} failed")
    return count / seconds


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--images", type=int, default=1000)
    parser.add_argument("--work", type=Path, default=Path(tempfile.gettempdir()) / "undemon-bench-ray")
    parser.add_argument("--local-against-ray-only", action="store_true",
                        help="the A-B-B-A block alone (no C-B-B-C, no D): for long runs")
    parser.add_argument("--pause", type=int, metavar="PID",
                        help="stop this process's group (a training run of one's own) while timing")
    opts = parser.parse_args()
    stamp = datetime.datetime.now().strftime("%Y-%m-%d-%H%M")
    log = Log(HERE / f"{stamp}.txt")
    log(f"# undemon-infer depth: local against --ray on a local Ray cluster, {opts.images} images 1242x375, {stamp}")
    log(f"command: {' '.join([Path(sys.executable).name, *sys.argv])} (cwd {os.getcwd()}, nice {os.nice(0)})")
    machine(log)
    with Paused(opts.pause, log):
        load(log, "before")
        timed(opts, log)
    load(log, "after")


class Paused:
    """While open, the process group of ``pid`` is stopped (SIGSTOP); resumed on leaving, also on
    an error or a signal. Nothing for ``pid`` None."""

    def __init__(self, pid: int | None, log: Log) -> None:
        self.group = os.getpgid(pid) if pid else None
        self.log = log

    def __enter__(self) -> Paused:
        if self.group is not None:
            signal.signal(signal.SIGTERM, lambda *_: sys.exit(143))
            os.killpg(self.group, signal.SIGSTOP)
            self.log(f"paused: process group {self.group} (SIGSTOP) at {time.strftime('%H:%M:%S')} for the timed runs")
        else:
            self.log(f"cores: {os.cpu_count()}; nothing paused: whatever else runs shares them (the ps lines)")
        return self

    def __exit__(self, *exc: object) -> None:
        if self.group is not None:
            os.killpg(self.group, signal.SIGCONT)
            self.log(f"resumed: process group {self.group} (SIGCONT) at {time.strftime('%H:%M:%S')}")


def timed(opts: argparse.Namespace, log: Log) -> None:
    """The cluster started, the runs in their order, and the ratios logged."""
    images = opts.work / "images"
    make_images(images, opts.images)
    folder, env = cluster_folder("urb")
    try:
        address = start_cluster(folder, env)
        log(f"cluster: ray start --head --port={address.rsplit(':', 1)[1]} --num-cpus={os.cpu_count()} "
            f"(started before the runs, not timed)")
        rates: dict[str, list[float]] = {}
        warm = opts.work / "warm"
        warm.mkdir(exist_ok=True)
        for path in sorted(images.iterdir())[:50]:
            shutil.copyfile(path, warm / path.name)
        run(log, "warm-up ray 2 actors (not in the figures)", ["--ray", address], warm, opts.work / "out_warm", env, 50)
        a, b = ("A local", []), ("B ray 2 actors x 1 thread", ["--ray", address])
        c = ("C ray 1 actor x 1 thread", ["--ray", address, "--ray-actors", "1"])
        plan = [a, b, b, a, c, b, b, c, ("D ray 1 actor x 2 threads", ["--ray", address, "--ray-actors", "1", "--threads", "2"])]
        if opts.local_against_ray_only:
            plan = plan[:4]
        outs = {"A local": opts.work / "out_local", "B ray 2 actors x 1 thread": opts.work / "out_ray"}
        for i, (label, args) in enumerate(plan):
            out = outs.get(label, opts.work / "out_other")
            rates.setdefault(label, []).append(run(log, label, args, images, out, env, opts.images))
            if i == 1:
                log(f"    files of the first --ray run equal the first local run's: "
                    f"{digest(opts.work / 'out_ray') == digest(opts.work / 'out_local')}")
    finally:
        stop_cluster(folder)
        shutil.rmtree(folder, ignore_errors=True)
    mean = {k: sum(v) / len(v) for k, v in rates.items()}
    local, ray2 = mean["A local"], sum(rates["B ray 2 actors x 1 thread"][:2]) / 2
    log(f"A-B-B-A: local {local:.1f} images/s, --ray 2 actors {ray2:.1f} images/s: ratio {100 * ray2 / local:.0f}% "
        f"(target >= 85%); runs {', '.join(f'{r:.1f}' for r in rates['A local'])} (A) and "
        f"{', '.join(f'{r:.1f}' for r in rates['B ray 2 actors x 1 thread'][:2])} (B)")
    if not opts.local_against_ray_only:
        log_one_against_two(log, rates, mean)
    for name in ("out_local", "out_ray", "out_other", "out_warm", "warm"):
        shutil.rmtree(opts.work / name, ignore_errors=True)
    log(f"raw output: {log.path.relative_to(ROOT)}")


def log_one_against_two(log: Log, rates: dict[str, list[float]], mean: dict[str, float]) -> None:
    """The C-B-B-C line: 1 actor against 2, and 1 actor of 2 threads."""
    one, two = mean["C ray 1 actor x 1 thread"], sum(rates["B ray 2 actors x 1 thread"][2:]) / 2
    log(f"C-B-B-C: --ray 1 actor x 1 thread {one:.1f} images/s, 2 actors x 1 thread {two:.1f} images/s "
        f"(2 actors / 1: {two / one:.2f}); 1 actor x 2 threads (once, last): {mean['D ray 1 actor x 2 threads']:.1f}")


if __name__ == "__main__":
    main()
