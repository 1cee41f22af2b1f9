"""Thread counts of the folder pipelines on this machine, alternating: the defaults' evidence.

    python benchmarks/runtime-2026-12-15/pipeline_threads.py odometry FRAMES_DIR [--model DIR] [--rounds 5]
    python benchmarks/runtime-2026-12-15/pipeline_threads.py depth FRAMES_DIR [--model DIR] [--rounds 3]

odometry: the pose network alone (runtime.odometry_job.run_odometry_job) with 1 and with 2
inference threads (``pose_only_threads`` picks 1 on 2 cores). depth: the depth job
(runtime.depth_job.run_depth_job, default outputs) with 1 and with 2 decoding threads
(``decode_workers`` picks 1 on 2 cores). Prints each run's rate and the medians.
"""

from __future__ import annotations

import argparse
import shutil
import tempfile
import time
from pathlib import Path

import numpy as np

import undemon.runtime.depth_job as depth_job
from undemon.runtime.bundle import ModelBundle
from undemon.runtime.depth import DepthEstimator
from undemon.runtime.inputs import expand_inputs, open_sequence
from undemon.runtime.motion import PoseNetSource
from undemon.runtime.odometry_job import run_odometry_job


def _odometry(frames: Path, model: Path | None, threads: int) -> float:
    source = PoseNetSource(ModelBundle.load(model, need=("pose",), threads=threads))
    out = Path(tempfile.mkdtemp(prefix="undemon-threads-"))
    try:
        t0 = time.perf_counter()
        summary = run_odometry_job(open_sequence(frames), out, source)
        return summary.frames / (time.perf_counter() - t0)
    finally:
        shutil.rmtree(out, ignore_errors=True)


def _depth(frames: Path, model: Path | None, workers: int) -> float:
    estimator = DepthEstimator(ModelBundle.load(model, need=("disp",)))
    out = Path(tempfile.mkdtemp(prefix="undemon-threads-"))
    chosen = depth_job.decode_workers
    depth_job.decode_workers = lambda cores=None: workers  # the one setting compared
    try:
        t0 = time.perf_counter()
        summary = depth_job.run_depth_job(expand_inputs([str(frames)]), out, estimator)
        return summary.images / (time.perf_counter() - t0)
    finally:
        depth_job.decode_workers = chosen
        shutil.rmtree(out, ignore_errors=True)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("task", choices=("odometry", "depth"))
    ap.add_argument("frames", type=Path)
    ap.add_argument("--model", type=Path, default=None, help="model folder [the bundled model]")
    ap.add_argument("--rounds", type=int, default=5)
    args = ap.parse_args()
    run = _odometry if args.task == "odometry" else _depth
    what = "inference threads" if args.task == "odometry" else "decoding threads"
    rates: dict[int, list[float]] = {1: [], 2: []}
    for _ in range(args.rounds):
        for n in rates:
            rates[n].append(run(args.frames, args.model, n))
            print(f"{args.task}, {n} {what}: {rates[n][-1]:.1f} per second", flush=True)
    print(f"median: 1 {what} {np.median(rates[1]):.1f}/s, 2 {what} {np.median(rates[2]):.1f}/s")


if __name__ == "__main__":
    main()
