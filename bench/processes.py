"""End-to-end runs of ``undemon-infer``'s jobs in subprocesses (``undemon.bench.infer_child``: the
runtime's depth and odometry jobs, no CLI): throughput and memory.

Throughput excludes interpreter start-up and model loading: each command runs twice, on a few
and on many inputs, and the rate is (n_many - n_few) / (t_many - t_few); it includes reading
and decoding the images, the network, and writing every output file. Memory: the child's
resident set size is sampled from ``/proc/PID/status`` every 20 ms: its peak, and its growth from
25-45% to 75-95% of the run (start-up and the final teardown left out; "flat" = no growth).
Without ``/proc`` only the peak from ``resource.getrusage`` is known.
"""

from __future__ import annotations

import os
import resource
import shutil
import subprocess
import sys
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

__all__ = ["ProcessRun", "run_measured", "Throughput", "depth_throughput", "odometry_throughput", "frame_folder"]


@dataclass
class ProcessRun:
    """A finished subprocess: wall time (s), peak RSS (MB), RSS samples (s since start, MB)."""

    seconds: float
    peak_rss_mb: float
    samples: list[tuple[float, float]] = field(default_factory=list)
    returncode: int = 0
    stderr_tail: str = ""
    stderr_first: str = ""

    def rss_growth_mb(self) -> float | None:
        """Median RSS over 75-95% of the run minus the median over 25-45% (MB): growth while
        working, with start-up and the final teardown (which frees memory) left out; None
        without enough samples."""
        if len(self.samples) < 20:
            return None
        end = self.samples[-1][0]

        def median(lo: float, hi: float) -> float:
            return float(np.median([mb for t, mb in self.samples if lo * end <= t <= hi * end]))

        return median(0.75, 0.95) - median(0.25, 0.45)


def _rss_mb(pid: int) -> float | None:
    try:
        with open(f"/proc/{pid}/status", encoding="ascii") as handle:
            for line in handle:
                if line.startswith("VmRSS:"):
                    return int(line.split()[1]) / 1024.0
    except (OSError, ValueError):
        return None
    return None


def run_measured(cmd: Sequence[str], timeout: float = 1800, interval: float = 0.02) -> ProcessRun:
    """Run ``cmd`` (no shell), sampling its RSS; RuntimeError when it fails or times out."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss
    start = time.perf_counter()
    proc = subprocess.Popen(list(cmd), stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    samples: list[tuple[float, float]] = []
    try:
        while proc.poll() is None:
            mb = _rss_mb(proc.pid)
            if mb is not None:
                samples.append((time.perf_counter() - start, mb))
            if time.perf_counter() - start > timeout:
                proc.kill()
                raise RuntimeError(f"{' '.join(cmd[:4])} ... timed out after {timeout:.0f} s")
            time.sleep(interval)
        _, err = proc.communicate()
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    seconds = time.perf_counter() - start
    peak = max((mb for _, mb in samples), default=0.0)
    after = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss
    if not samples and after > before:  # no /proc: the children's peak (kB on Linux)
        peak = after / 1024.0
    lines = err.strip().splitlines()
    run = ProcessRun(seconds, peak, samples, proc.returncode, "\n".join(lines[-3:]), lines[0] if lines else "")
    if proc.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd[2:5])} ... failed (exit {proc.returncode}): {run.stderr_tail}")
    return run


@dataclass(frozen=True)
class Throughput:
    """Items per second of an ``undemon-infer`` command, and the big run's memory."""

    command: str
    items: int
    per_second: float
    big_run: ProcessRun


def frame_folder(sources: Sequence[Path], folder: Path, count: int) -> Path:
    """``folder`` with ``count`` frames ``%06d.png`` cycling through ``sources`` (hard links when
    possible, else copies): many distinct files to decode without rendering each one."""
    if folder.exists():
        shutil.rmtree(folder)
    folder.mkdir(parents=True)
    for i in range(count):
        src, dst = sources[i % len(sources)], folder / f"{i:06d}.png"
        try:
            os.link(src, dst)
        except OSError:
            shutil.copyfile(src, dst)
    return folder


def _infer(args: Sequence[str]) -> list[str]:
    return [sys.executable, "-m", "undemon.bench.infer_child", *args]


def _two_runs(label: str, make_args, sources: Sequence[Path], work: Path, few: int, many: int) -> Throughput:  # noqa: ANN001
    """Rate from a run on ``few`` and one on ``many`` inputs (``few`` = 0: one run, start-up included)."""
    runs = []
    for n in ((few, many) if few > 0 else (many,)):
        frames = frame_folder(sources, work / f"in_{n}", n)
        out = work / f"out_{n}"
        try:
            runs.append(run_measured(_infer(make_args(frames, out))))
        finally:
            shutil.rmtree(out, ignore_errors=True)
            shutil.rmtree(frames, ignore_errors=True)
    extra = runs[-1].seconds - (runs[0].seconds if few > 0 else 0.0)
    rate = (many - few) / extra if extra > 0 else float("inf")
    return Throughput(label + ("" if few > 0 else " (start-up included)"), many, rate, runs[-1])


def depth_throughput(model_dir: Path, sources: Sequence[Path], work: Path, images: int, threads: int,
                     few: int = 4) -> Throughput:
    """``undemon-infer depth FOLDER --model model_dir`` images/s (decode + network + writing)."""
    def args(frames: Path, out: Path) -> list[str]:
        return ["depth", str(frames), str(out), str(model_dir), str(threads)]

    return _two_runs("undemon-infer depth", args, sources, work, few, max(images, few + 1))


def odometry_throughput(model_dir: Path, sources: Sequence[Path], work: Path, frames: int, threads: int,
                        few: int = 3) -> Throughput:
    """``undemon-infer odometry FOLDER --model model_dir`` frames/s (pose network only)."""
    def args(folder: Path, out: Path) -> list[str]:
        return ["odometry", str(folder), str(out), str(model_dir), str(threads)]

    return _two_runs("undemon-infer odometry", args, sources, work, few, max(frames, few + 1))
