"""One callable per (network, runtime) pair, each running the same network on the same input.

Runtimes: ``ort-fp32`` / ``ort-int8`` (onnxruntime, the session settings of ``undemon.runtime``),
``opencv-dnn`` (``cv2.dnn.readNetFromONNX`` on the fp32 file), ``torch-eager`` (the PyTorch
network rebuilt from the fp32 file's weights and the export's ``model.json`` config; only when
torch is importable). A runtime that cannot run a model yields a ``Skipped`` with the reason.
"""

from __future__ import annotations

import json
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from undemon.errors import first_line

__all__ = ["Runner", "Skipped", "ort_runner", "opencv_runner", "torch_runner", "RUNTIMES"]

RUNTIMES = ("ort-fp32", "ort-int8", "torch-eager", "opencv-dnn")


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


def ort_runner(kind: str, path: Path, x: np.ndarray, threads: int) -> Runner | Skipped:
    """onnxruntime session on ``path`` (undemon's settings: graph optimisation ALL, ``threads``)."""
    from undemon.errors import ModelError
    from undemon.runtime.bundle import OnnxModel

    try:
        model = OnnxModel.open(path, threads)
    except ModelError as exc:
        return Skipped(kind, "ort", first_line(exc))
    precision = model.metadata.precision
    feed = {model.input_name: np.ascontiguousarray(x, np.float32)}
    names = list(model.output_names)
    return Runner(kind, f"ort-{precision}", lambda: model.session.run(names, feed), path.name, precision)


def opencv_runner(kind: str, path: Path, x: np.ndarray, threads: int) -> Runner | Skipped:
    """OpenCV dnn (``readNetFromONNX``, OpenCV backend, CPU target) on the fp32 file."""
    import cv2

    try:
        cv2.setNumThreads(int(threads))
        net = cv2.dnn.readNetFromONNX(str(path))
        net.setPreferableBackend(cv2.dnn.DNN_BACKEND_OPENCV)
        net.setPreferableTarget(cv2.dnn.DNN_TARGET_CPU)
        blob = np.ascontiguousarray(x, np.float32)
        net.setInput(blob)
        net.forward()  # fails here for unsupported layers
    except Exception as exc:  # noqa: BLE001 - cv2.error and others: report, do not crash
        return Skipped(kind, "opencv-dnn", f"OpenCV {cv2.__version__} cannot run {path.name}: {first_line(exc)}")

    def run() -> object:
        net.setInput(blob)
        return net.forward()

    return Runner(kind, "opencv-dnn", run, path.name, "fp32", f"OpenCV {cv2.__version__}")


def _torch_module(kind: str, path: Path):  # noqa: ANN202 - torch types are optional here
    """The export wrapper module of ``kind`` with the weights stored in the fp32 ONNX file."""
    import onnx
    import torch
    from onnx import numpy_helper

    from undemon.export.wrappers import DispExport, PoseExport
    from undemon.train.checkpoint import build_networks

    summary = path.parent / "model.json"
    if not summary.is_file():
        raise ValueError(f"no model.json beside {path.name} (its network config is needed)")
    config = json.loads(summary.read_text(encoding="utf-8"))["config"]
    disp, pose = build_networks(config)
    net = disp if kind == "disp" else pose
    model = onnx.load(str(path))
    inits = {t.name: t for t in model.graph.initializer}
    # the exporter stores identical tensors (e.g. all-zero biases) once and passes them on through
    # Identity nodes that keep the torch names
    for node in model.graph.node:
        if node.op_type == "Identity" and node.input[0] in inits:
            inits.setdefault(node.output[0], inits[node.input[0]])
    # weights keep their torch names; each bias is taken from the node that uses the weight
    state = {}
    for node in model.graph.node:
        weight = node.input[1] if node.op_type in ("Conv", "Gemm") and len(node.input) > 1 else ""
        if weight in inits and weight.startswith("net.") and weight.endswith(".weight"):
            prefix = weight[len("net."):-len(".weight")]
            state[f"{prefix}.weight"] = torch.from_numpy(numpy_helper.to_array(inits[weight]).copy())
            if len(node.input) > 2 and node.input[2] in inits:
                state[f"{prefix}.bias"] = torch.from_numpy(numpy_helper.to_array(inits[node.input[2]]).copy())
    net.load_state_dict(state, strict=True)
    return (DispExport(net) if kind == "disp" else PoseExport(net)).eval()


def torch_runner(kind: str, path: Path, x: np.ndarray, threads: int, module=None) -> Runner | Skipped:  # noqa: ANN001
    """PyTorch eager (``inference_mode``, ``threads`` intra-op threads) on the same network."""
    try:
        import torch
    except ImportError:
        return Skipped(kind, "torch-eager", "torch is not installed")
    try:
        net = module if module is not None else _torch_module(kind, path)
    except Exception as exc:  # noqa: BLE001 - config / state-dict mismatches: report, do not crash
        return Skipped(kind, "torch-eager", f"cannot rebuild the torch network from {path.name}: {first_line(exc)}")
    torch.set_num_threads(int(threads))
    tx = torch.from_numpy(np.ascontiguousarray(x, np.float32))

    def run() -> object:
        with torch.inference_mode():
            return net(tx)

    return Runner(kind, "torch-eager", run, path.name, "fp32", f"torch {torch.__version__}")
