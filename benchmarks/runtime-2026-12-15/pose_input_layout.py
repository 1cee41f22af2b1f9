"""The paper-size PoseNet on OpenVINO bf16: how its input reaches the network, side by side.

    python benchmarks/runtime-2026-12-15/pose_input_layout.py POSE_ONNX [--runs 50]

Three ways, timed in undemon-bench's interleaved blocks (undemon.bench.stats.time_blocks):
NCHW float32 copied into OpenVINO's tensor (before this change), NCHW read in place
(share_inputs), and NHWC read in place with OpenVINO's preprocessing turning it into NCHW
(what undemon-infer does now: OpenVinoSession(channels_last=True)).
"""

from __future__ import annotations

import argparse

import numpy as np

from undemon.bench.stats import time_blocks
from undemon.runtime.backends import OpenVinoSession


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("pose_onnx")
    ap.add_argument("--runs", type=int, default=50)
    args = ap.parse_args()
    nchw = OpenVinoSession(args.pose_onnx, "bf16", 2, channels_last=False)
    nhwc = OpenVinoSession(args.pose_onnx, "bf16", 2, channels_last=True)
    x = np.random.default_rng(0).random(tuple(int(d) for d in nchw.input_shape), dtype=np.float32)
    x_nhwc = np.ascontiguousarray(x.transpose(0, 2, 3, 1))
    request = nchw._request
    runners = {"NCHW, copied": lambda: request.infer({0: x}, share_inputs=False),
               "NCHW, in place": lambda: nchw.run(x),
               "NHWC, in place": lambda: nhwc.run_channels_last(x_nhwc)}
    timing = time_blocks(runners, runs=args.runs, block=5, settle=0.3)
    for name, s in timing.stats.items():
        print(f"{name:16s} p50 {s.p50_ms:.2f} ms, mean {s.mean_ms:.2f}, min {s.min_ms:.2f} ({s.runs} runs)")
    same = np.abs(nchw.run(x)[0] - nhwc.run_channels_last(x_nhwc)[0]).max()
    print(f"largest difference between the NCHW and NHWC outputs: {same:.2e}")


if __name__ == "__main__":
    main()
