"""Long runs hold constant memory: peak RSS of ``undemon-infer depth`` over N images and
``undemon-infer odometry`` over N frames, for a short and a long N (not a unit test).

Each run is a real process over a folder of synthetic PNG frames (a few textures under many
names, so making 5000 files is cheap). Once its first output exists (imports and model loading
are over), its RSS is sampled from /proc every 0.1 s; its peak RSS is the kernel's high-water
mark (VmHWM) read in the same samples. Constant memory shows as (a) the same peak for the short and the long run and (b) no
RSS growth between the first and the second half of a run.

Usage::

    python benchmarks/long_run_memory.py                      # tiny random model, 500 and 5000
    python benchmarks/long_run_memory.py --model export/ --counts 500 5000 --size 128x256
    python benchmarks/long_run_memory.py --json result.json

Without --model a tiny random-weight model (1/16 width, 128x256) is exported first (needs torch);
its speed, not its weights, matters here. Outputs go to a temporary folder that is removed.
"""

from __future__ import annotations

import argparse
import datetime
import json
import os
import platform
import shutil
import subprocess
import sys
import tempfile
import threading
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

__all__ = ["RunMemory", "make_frames", "measure", "main"]


@dataclass
class RunMemory:
    """Memory of one run: peak RSS (MiB), median RSS of the first and second half of the samples."""

    command: str
    items: int
    seconds: float
    peak_rss_mib: float
    rss_first_half_mib: float
    rss_second_half_mib: float
    samples: int
    exit_code: int
    rss_deciles_mib: list[float]  # median RSS of each tenth of the run (a plateau, or a slope)

    @property
    def growth_mib(self) -> float:
        """Median RSS of the second half minus that of the first half."""
        return self.rss_second_half_mib - self.rss_first_half_mib


def make_frames(folder: Path, count: int, height: int, width: int, seed: int = 0) -> Path:
    """``count`` PNG frames ``%06d.png`` of ``width`` x ``height`` (8 textures, repeated)."""
    import cv2

    folder.mkdir(parents=True, exist_ok=True)
    rng = np.random.default_rng(seed)
    textures = [cv2.imencode(".png", cv2.resize(rng.integers(0, 256, (max(height // 8, 1), max(width // 8, 1), 3),
                                                             dtype=np.uint8), (width, height)))[1].tobytes()
                for _ in range(8)]
    for i in range(count):
        (folder / f"{i:06d}.png").write_bytes(textures[i % len(textures)])
    return folder


def _status_mib(pid: int) -> dict[str, float]:
    """VmRSS and VmHWM (peak RSS since exec) of ``pid`` in MiB; {} once it has exited."""
    values = {}
    try:
        with open(f"/proc/{pid}/status", encoding="ascii") as handle:
            for line in handle:
                key = line.split(":", 1)[0]
                if key in ("VmRSS", "VmHWM"):
                    values[key] = int(line.split()[1]) / 1024.0
    except OSError:
        return {}
    return values


def measure(args: list[str], items: int, started: Callable[[], bool] = lambda: True,
            interval_s: float = 0.1) -> RunMemory:
    """Run ``python -m undemon.cli.infer ARGS``; sample its RSS once ``started()`` (the first output
    exists: imports and model loading are over); its peak RSS is the last VmHWM read (rusage's
    ru_maxrss would also count the forked parent's pages before exec)."""
    cmd = [sys.executable, "-m", "undemon.cli.infer", *args]
    start = time.perf_counter()
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    samples: list[float] = []
    peak = [0.0]
    stop = threading.Event()

    def sample() -> None:
        running = False
        while not stop.is_set():
            running = running or started()
            status = _status_mib(proc.pid)
            peak[0] = max(peak[0], status.get("VmHWM", 0.0))
            if running and "VmRSS" in status:
                samples.append(status["VmRSS"])
            stop.wait(interval_s)

    sampler = threading.Thread(target=sample, daemon=True)
    sampler.start()
    stderr_tail = proc.stderr.read()[-2000:] if proc.stderr else ""
    _, status, _usage = os.wait4(proc.pid, 0)
    stop.set()
    sampler.join()
    proc.returncode = os.waitstatus_to_exitcode(status)
    seconds = time.perf_counter() - start
    if proc.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)} failed ({proc.returncode}): {stderr_tail}")
    steady = samples
    half = len(steady) // 2
    return RunMemory(command=" ".join(["undemon-infer", *args]), items=items, seconds=seconds,
                     peak_rss_mib=peak[0],
                     rss_first_half_mib=float(np.median(steady[:half])) if half else float("nan"),
                     rss_second_half_mib=float(np.median(steady[half:])) if steady else float("nan"),
                     samples=len(samples), exit_code=proc.returncode,
                     rss_deciles_mib=[round(float(np.median(part)), 1) for part in np.array_split(steady, 10)
                                      if len(part)])


def _tiny_model(folder: Path) -> Path:
    """Export a random-weight 1/16-width model at 128x256 into ``folder`` (needs torch)."""
    import torch

    from undemon.export import export_checkpoint
    from undemon.train.checkpoint import build_networks, save_checkpoint

    config = {"height": 128, "width": 256, "width_mult": 0.0625, "min_channels": 4, "snippet": 3}
    torch.manual_seed(0)
    disp, pose = build_networks(config)
    state = {"step": 0, "config": config, "disp_net": disp.state_dict(), "pose_net": pose.state_dict(),
             "camera": {"fx": 180.0, "fy": 180.0, "cx": 128.0, "cy": 64.0, "width": 256, "height": 128},
             "baseline_m": 0.54}
    ckpt = save_checkpoint(folder / "tiny.pt", state)
    export_checkpoint(ckpt, folder / "model")
    return folder / "model"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--model", type=Path, default=None, help="undemon-export folder [a tiny random model]")
    parser.add_argument("--counts", type=int, nargs="+", default=[500, 5000], help="images / frames per run")
    parser.add_argument("--size", default="64x128", help="frame size HxW [64x128]")
    parser.add_argument("--threads", type=int, default=None, help="onnxruntime threads [all cores]")
    parser.add_argument("--json", type=Path, default=None, help="write the results here")
    opts = parser.parse_args(argv)
    height, width = (int(v) for v in opts.size.lower().split("x"))
    work = Path(tempfile.mkdtemp(prefix="undemon-memory-"))
    results: list[RunMemory] = []
    try:
        model = opts.model or _tiny_model(work)
        frames = make_frames(work / "frames", max(opts.counts), height, width)
        threads = ["--threads", str(opts.threads)] if opts.threads else []
        for count in sorted(opts.counts):
            subset = work / f"in_{count}"
            subset.mkdir()
            for i in range(count):
                os.link(frames / f"{i:06d}.png", subset / f"{i:06d}.png")
            for kind, extra in (("depth", []), ("odometry", []), ("odometry", ["--depth"])):
                out = work / f"out_{kind}_{count}"
                first = out / ("poses_kitti.txt.partial" if kind == "odometry" else "000000_disp.png")
                run = measure([kind, str(subset), "--out", str(out), "--model", str(model), *extra, *threads], count,
                              started=first.exists)
                results.append(run)
                print(f"{run.command.replace(str(work), '$WORK')}: {count} in {run.seconds:.0f} s, peak RSS "
                      f"{run.peak_rss_mib:.0f} MiB, median RSS first/second half {run.rss_first_half_mib:.0f} / "
                      f"{run.rss_second_half_mib:.0f} MiB (growth {run.growth_mib:+.1f} MiB); RSS by tenths: "
                      f"{' '.join(f'{v:.0f}' for v in run.rss_deciles_mib)}", flush=True)
                shutil.rmtree(out)
            shutil.rmtree(subset)
    finally:
        shutil.rmtree(work, ignore_errors=True)
    if opts.json is not None:
        record = {"date": datetime.datetime.now().astimezone().isoformat(timespec="seconds"),
                  "machine": f"{platform.node()} {platform.machine()} {os.cpu_count()} cores",
                  "python": platform.python_version(), "size": [height, width],
                  "runs": [asdict(r) | {"growth_mib": r.growth_mib} for r in results]}
        opts.json.write_text(json.dumps(record, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
