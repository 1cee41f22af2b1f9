"""GEMM rate of each backend at each precision: the floors of the latency table.

``python -m undemon.bench.gemm BACKEND PRECISION THREADS REPEAT PROBE...`` prints, for each probe,
the best-of-``REPEAT`` rate in FLOP/s (1 multiply-add = 2 FLOP), run the way that backend runs
the networks. Probes: ``mm:N`` (an ``N x N @ N x N`` product with a constant weight) and
``conv:C:H:W`` (a 3x3 convolution, C -> C channels at H x W: the networks' main op):

* ``numpy`` fp32: ``a @ b`` (the BLAS numpy links; mm only);
* ``onnxruntime`` fp32: MatMul / Conv; int8: MatMulInteger u8 x s8 and the QDQ Conv (QLinearConv);
* ``openvino`` fp32 / bf16: the fp32 files at that inference precision; int8: the QDQ files;
* ``torch`` fp32: ``matmul`` / ``conv2d`` under ``inference_mode``; ``opencv`` fp32: ``cv2.dnn``.

A backend's floor rate is its fastest probe. The parent (``gemm_rate``) runs the probes in a fresh
interpreter with the thread count pinned.
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

__all__ = ["gemm_rate", "GEMM_BACKENDS", "measure"]

#: (backend, precision) pairs that have a GEMM probe
GEMM_BACKENDS = (("numpy", "fp32"), ("onnxruntime", "fp32"), ("onnxruntime", "int8"), ("openvino", "fp32"),
                 ("openvino", "bf16"), ("openvino", "int8"), ("torch", "fp32"), ("opencv", "fp32"))


def _flop(probe: str) -> float:
    kind, *dims = probe.split(":")
    if kind == "mm":
        return 2.0 * int(dims[0]) ** 3
    c, h, w = (int(d) for d in dims)
    return 2.0 * c * c * 9 * h * w


def _runner(backend: str, precision: str, probe: str, threads: int, folder: Path) -> Callable[[], object] | None:
    """A callable running ``probe`` on ``backend`` at ``precision``; None where it has no such probe."""
    from undemon.bench.onnx_bytes import conv_model, gemm_model

    rng = np.random.default_rng(1)
    op, *dims = probe.split(":")
    shape = (int(dims[0]),) * 2 if op == "mm" else (1, *(int(d) for d in dims))
    x = rng.random(shape, dtype=np.float32)
    if backend == "numpy":
        if op != "mm":
            return None
        b = rng.random(shape, dtype=np.float32)
        return lambda: x @ b
    if backend == "torch":
        import torch

        torch.set_num_threads(threads)
        tx = torch.from_numpy(x)
        tw = torch.from_numpy(rng.random(shape if op == "mm" else (shape[1], shape[1], 3, 3), dtype=np.float32))

        def run_torch() -> object:
            with torch.inference_mode():
                return torch.matmul(tx, tw) if op == "mm" else torch.nn.functional.conv2d(tx, tw, padding=1)
        return run_torch
    if precision == "int8" and backend == "onnxruntime":
        kind = "int8-integer" if op == "mm" else "int8-qdq"
    else:
        kind = "int8-qdq" if precision == "int8" else "fp32"
    path = folder / f"{probe.replace(':', '_')}_{kind}.onnx"
    path.write_bytes(gemm_model(kind, shape[0]) if op == "mm" else conv_model(kind, *shape[1:]))
    if backend == "onnxruntime":
        import onnxruntime as ort

        from undemon.runtime.session import session_options

        s = ort.InferenceSession(str(path), session_options(threads), providers=["CPUExecutionProvider"])
        feed = {"x": rng.integers(0, 256, shape, dtype=np.uint8) if kind == "int8-integer" else x}
        return lambda: s.run(None, feed)
    if backend == "openvino":
        from undemon.runtime.backends import OpenVinoSession

        session = OpenVinoSession(path, precision, threads)
        return lambda: session.run(x)
    if backend == "opencv":
        import cv2

        cv2.setNumThreads(threads)
        net = cv2.dnn.readNetFromONNX(str(path))

        def run_cv() -> object:
            net.setInput(x)
            return net.forward()
        return run_cv
    raise ValueError(f"no GEMM probe for {backend} {precision}")


def measure(backend: str, precision: str, probes: list[str], threads: int, repeat: int) -> dict[str, float]:
    """Best-of-``repeat`` FLOP/s per probe in this process (after one untimed run each)."""
    rates = {}
    with tempfile.TemporaryDirectory(prefix="undemon-gemm-") as tmp:
        for probe in probes:
            run = _runner(backend, precision, probe, threads, Path(tmp))
            if run is None:
                continue
            run()
            best = float("inf")
            for _ in range(repeat):
                t0 = time.perf_counter()
                run()
                best = min(best, time.perf_counter() - t0)
            rates[probe] = _flop(probe) / best
    return rates


def _child_env(threads: int) -> dict[str, str]:
    env = dict(os.environ)
    for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMEXPR_NUM_THREADS"):
        env[var] = str(int(threads))
    return env


def gemm_rate(backend: str, precision: str, threads: int, probes: list[str], repeat: int = 5,
              timeout: float = 300) -> tuple[float, str, dict[str, float]]:
    """``measure`` in a fresh interpreter (thread pools pinned to ``threads``): the fastest rate
    (FLOP/s), its probe, and every probe's rate.

    Raises:
        RuntimeError: the measuring subprocess failed (the backend is missing or cannot run it).
    """
    cmd = [sys.executable, "-m", "undemon.bench.gemm", backend, precision, str(int(threads)), str(int(repeat)),
           *probes]
    proc = subprocess.run(cmd, capture_output=True, text=True, env=_child_env(threads), timeout=timeout, check=False)
    if proc.returncode != 0:
        last = proc.stderr.strip().splitlines()[-1:] or ["(no message)"]
        raise RuntimeError(f"{backend} {precision} GEMM measurement failed: {last[0][:200]}")
    rates = {}
    for line in proc.stdout.strip().splitlines():
        probe, _, value = line.partition(" ")
        rates[probe] = float(value)
    if not rates:
        raise RuntimeError(f"{backend} {precision} GEMM measurement printed no rate")
    best = max(rates, key=rates.__getitem__)
    return rates[best], best, rates


if __name__ == "__main__":
    b, p, t, r, *names = sys.argv[1:]
    for name, rate in measure(b, p, names, int(t), int(r)).items():
        print(name, rate)
