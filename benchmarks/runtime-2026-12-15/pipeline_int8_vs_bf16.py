"""undemon-infer depth on a folder with the bundled DispNet in OpenVINO int8 and in bf16, alternating.

    python benchmarks/runtime-2026-12-15/pipeline_int8_vs_bf16.py FRAMES_DIR [--rounds 3]

Runs the depth job (runtime.depth_job.run_depth_job: decoding threads, network, writer thread;
the default outputs) over every PNG of FRAMES_DIR once per precision per round, and prints the
images/s of each run and the CPU time per image. Where bf16 is faster alone (undemon-bench,
bundled_int8_vs_bf16.py), the folder run is what a user waits for.
"""

from __future__ import annotations

import argparse
import shutil
import tempfile
import time
from pathlib import Path

import numpy as np

from undemon.runtime.bundle import ModelBundle
from undemon.runtime.depth import DepthEstimator
from undemon.runtime.depth_job import run_depth_job
from undemon.runtime.inputs import expand_inputs


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("frames", type=Path)
    ap.add_argument("--rounds", type=int, default=3)
    args = ap.parse_args()
    rates: dict[str, list[float]] = {"int8": [], "bf16": []}
    for _ in range(args.rounds):
        for precision in rates:
            est = DepthEstimator(ModelBundle.load(None, need=("disp",), backend="openvino", precision=precision))
            out = Path(tempfile.mkdtemp(prefix="undemon-pipe-"))
            try:
                t0, c0 = time.perf_counter(), time.process_time()
                summary = run_depth_job(expand_inputs([str(args.frames)]), out, est)
                wall, cpu = time.perf_counter() - t0, time.process_time() - c0
            finally:
                shutil.rmtree(out, ignore_errors=True)
            rates[precision].append(summary.images / wall)
            print(f"{precision}: {summary.images / wall:.1f} images/s over {summary.images} images, "
                  f"CPU {1000 * cpu / summary.images:.1f} ms per image", flush=True)
    a, b = np.median(rates["int8"]), np.median(rates["bf16"])
    print(f"median images/s: int8 {a:.1f}, bf16 {b:.1f}: int8 / bf16 = {a / b:.2f}x")


if __name__ == "__main__":
    main()
