"""One callable per (network, runtime) pair, each running the same network on the same input.

Runtimes: ``BACKEND-PRECISION`` for every backend x precision of ``undemon.runtime.backends``
(``onnxruntime-fp32``, ``onnxruntime-int8``, ``openvino-fp32``, ``openvino-bf16``,
``openvino-int8``: the runtime's own sessions, what ``undemon-infer --backend B --precision P``
runs), ``opencv-dnn`` (``cv2.dnn.readNetFromONNX`` on the fp32 file) and ``torch-eager`` (the
PyTorch network rebuilt from the fp32 file's weights, ``undemon.export.torch_rebuild``; only
when torch and onnx are importable). A pair that cannot run yields a ``Skipped`` with the reason.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from undemon.errors import first_line
from undemon.runtime.backends import BACKENDS, PRECISIONS
from undemon.wording import install_hint

__all__ = ["Runner", "Skipped", "backend_runner", "opencv_runner", "torch_runner", "RUNTIMES", "BACKEND_RUNTIMES",
           "runtime_name", "floor_key"]

#: every backend x precision, then the two references
BACKEND_RUNTIMES = tuple(f"{b}-{p}" for b in BACKENDS for p in PRECISIONS)
RUNTIMES = (*BACKEND_RUNTIMES, "torch-eager", "opencv-dnn")


def runtime_name(backend: str, precision: str) -> str:
    """``onnxruntime-int8`` etc."""
    return f"{backend}-{precision}"


def floor_key(runtime: str) -> tuple[str, str]:
    """The (backend, precision) GEMM probe that bounds ``runtime`` (``undemon.bench.gemm``)."""
    if runtime == "torch-eager":
        return "torch", "fp32"
    if runtime == "opencv-dnn":
        return "opencv", "fp32"
    backend, _, precision = runtime.rpartition("-")
    return backend, precision


@dataclass
class Runner:
    """``fn()`` runs the network ``model`` ("disp" / "pose") once with runtime ``runtime``."""

    model: str
    runtime: str
    fn: Callable[[], object]
    file: str
    precision: str
    note: str = ""


@dataclass(frozen=True)
class Skipped:
    """A (model, runtime) pair that could not be run, and why (one line)."""

    model: str
    runtime: str
    reason: str


def backend_runner(kind: str, path: Path, x: np.ndarray, threads: int, backend: str,
                   precision: str) -> Runner | Skipped:
    """The runtime's session (``OnnxModel.open``) on ``path`` with ``backend`` at ``precision``."""
    from undemon.errors import UndemonError
    from undemon.runtime.bundle import OnnxModel

    name = runtime_name(backend, precision)
    try:
        model = OnnxModel.open(path, threads, backend=backend, precision=precision)
    except UndemonError as exc:
        return Skipped(kind, name, first_line(exc))
    names = [model.output_names[0]]
    if model.channels_last:  # the layout undemon-infer feeds this session (the pose net on OpenVINO)
        x_nhwc = np.ascontiguousarray(x.transpose(0, 2, 3, 1))
        model.run_channels_last(x_nhwc, names)
        return Runner(kind, name, lambda: model.session.run_channels_last(x_nhwc, names), path.name, precision)
    model.run(x, names)
    return Runner(kind, name, lambda: model.session.run(x, names), path.name, precision)


def opencv_runner(kind: str, path: Path, x: np.ndarray, threads: int) -> Runner | Skipped:
    """OpenCV dnn (``readNetFromONNX``, its default backend and CPU target) on the fp32 file."""
    import cv2

    try:
        cv2.setNumThreads(int(threads))
        net = cv2.dnn.readNetFromONNX(str(path))  # OpenCV's own backend on the CPU (its default)
        blob = np.ascontiguousarray(x, np.float32)
        net.setInput(blob)
        net.forward()  # fails here for unsupported layers
    except Exception as exc:  # noqa: BLE001 - cv2.error and others: report, do not crash
        return Skipped(kind, "opencv-dnn", f"OpenCV {cv2.__version__} cannot run {path.name}: {first_line(exc)}")

    def run() -> object:
        net.setInput(blob)
        return net.forward()

    return Runner(kind, "opencv-dnn", run, path.name, "fp32", f"OpenCV {cv2.__version__}")


def torch_runner(kind: str, path: Path, x: np.ndarray, threads: int) -> Runner | Skipped:
    """PyTorch eager (``inference_mode``, ``threads`` intra-op threads) on the same network."""
    try:
        import torch

        from undemon.export.torch_rebuild import torch_module
    except ImportError as exc:
        return Skipped(kind, "torch-eager", f"{exc.name or 'torch'} is not installed ({install_hint('train')})")
    try:
        net = torch_module(kind, path)
    except Exception as exc:  # noqa: BLE001 - config / state-dict mismatches: report, do not crash
        return Skipped(kind, "torch-eager", f"cannot rebuild the torch network from {path.name}: {first_line(exc)}")
    torch.set_num_threads(int(threads))
    tx = torch.from_numpy(np.ascontiguousarray(x, np.float32))

    def run() -> object:
        with torch.inference_mode():
            return net(tx)

    return Runner(kind, "torch-eager", run, path.name, "fp32", f"torch {torch.__version__}")
