"""Latency of a short network by position after a pause: why undemon-bench warms each block up.

    python benchmarks/runtime-2026-12-15/warmup_positions.py POSE_ONNX [--blocks 30] [--calls 12]

Sleeps 0.3 s (the benchmark's settle pause), then times ``--calls`` back-to-back runs of the
pose network on OpenVINO bf16 (2 threads, the layout undemon-infer feeds), ``--blocks`` times;
prints the median latency at each position of a block.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from undemon.runtime.bundle import OnnxModel


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("pose_onnx")
    ap.add_argument("--blocks", type=int, default=30)
    ap.add_argument("--calls", type=int, default=12)
    args = ap.parse_args()
    model = OnnxModel.open(args.pose_onnx, 2, backend="openvino", precision="bf16")
    shape = tuple(int(d) for d in model.session.input_shape)
    x = np.random.default_rng(0).random((shape[0], shape[2], shape[3], shape[1]), dtype=np.float32)  # NHWC
    ms = np.zeros((args.blocks, args.calls))
    for b in range(args.blocks):
        time.sleep(0.3)
        for i in range(args.calls):
            t0 = time.perf_counter()
            model.run_channels_last(x)
            ms[b, i] = 1000 * (time.perf_counter() - t0)
    print(f"{model.path.name} on openvino bf16, 2 threads, after a 0.3 s sleep; median ms by position "
          f"(1..{args.calls}) over {args.blocks} blocks:")
    print(" ".join(f"{v:.2f}" for v in np.median(ms, axis=0)))
    print(f"p50 of calls 2-6 (one untimed call, then a block of 5): {np.median(ms[:, 1:6]):.2f} ms; "
          f"of calls 7-{args.calls}: {np.median(ms[:, 6:]):.2f} ms")


if __name__ == "__main__":
    main()
