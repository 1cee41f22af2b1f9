"""A model folder's DispNet (default: the bundled one), OpenVINO int8 against bf16, interleaved.

    python benchmarks/runtime-2026-12-15/bundled_int8_vs_bf16.py [--runs 150] [--model DIR]

The same loop as undemon-bench (undemon.bench.stats.time_blocks: 0.3 s settle pause, 20 ms warm-up
per block), with more runs than a benchmark run gives this pair, whose p50s are within noise there.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from undemon.bench.stats import time_blocks
from undemon.runtime.bundle import OnnxModel, default_model_dir


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=150)
    ap.add_argument("--model", type=Path, default=None, help="model folder [the bundled model]")
    args = ap.parse_args()
    folder = args.model or default_model_dir()
    int8 = OnnxModel.open(folder / "disp_int8.onnx", 2, backend="openvino", precision="int8")
    bf16 = OnnxModel.open(folder / "disp.onnx", 2, backend="openvino", precision="bf16")
    x = np.random.default_rng(0).random(tuple(int(d) for d in int8.session.input_shape), dtype=np.float32)
    timing = time_blocks({"openvino-int8": lambda: int8.session.run(x), "openvino-bf16": lambda: bf16.session.run(x)},
                         runs=args.runs, block=5, settle=0.3)
    for name, s in timing.stats.items():
        print(f"{name}: p50 {s.p50_ms:.2f} ms, mean {s.mean_ms:.2f}, min {s.min_ms:.2f} ({s.runs} runs)")
    a, b = timing.stats["openvino-int8"], timing.stats["openvino-bf16"]
    print(f"int8 / bf16: p50 {a.p50_ms / b.p50_ms:.2f}x, mean {a.mean_ms / b.mean_ms:.2f}x")


if __name__ == "__main__":
    main()
