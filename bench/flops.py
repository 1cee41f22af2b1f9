"""FLOP count of an ONNX model from its Conv / ConvTranspose / Gemm / MatMul shapes (onnxruntime).

The shapes come from onnxruntime's profiler on one run with graph optimisation off, so every
node is the file's own (no fused or re-laid-out kernels) and neither the ``onnx`` package nor
torch is needed. One multiply-accumulate (MAC) = 2 FLOP. Only these ops are counted (>99.9% of
the arithmetic of the undemon networks); elementwise ops, resizing and pooling are left out. In an
int8 (QDQ) file the convs run as DequantizeLinear + Conv here, so it counts like its fp32 source.
"""

from __future__ import annotations

import json
import os
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import onnxruntime as ort

from undemon.errors import ModelError, first_line

__all__ = ["LayerFlops", "count_flops_file"]

_COUNTED = ("Conv", "ConvTranspose", "Gemm", "MatMul")


@dataclass(frozen=True)
class LayerFlops:
    """MACs of one node: ``name``, ``op``, ``macs``, output shape."""

    name: str
    op: str
    macs: int
    output_shape: tuple[int, ...]

    @property
    def flops(self) -> int:
        """2 x MACs."""
        return 2 * self.macs


def _shape(entry: dict) -> tuple[int, ...]:
    return tuple(int(d) for d in next(iter(entry.values())))


def _macs(op: str, inputs: list[tuple[int, ...]], output: tuple[int, ...]) -> int:
    if op == "Conv":  # output elements x (C_in / group) x kH x kW
        return int(np.prod(output)) * int(np.prod(inputs[1][1:]))
    if op == "ConvTranspose":  # each input element scatters into (C_out / group) x kH x kW outputs
        return int(np.prod(inputs[0])) * int(np.prod(inputs[1][1:]))
    return int(np.prod(output)) * int(inputs[0][-1])  # Gemm / MatMul: M x N outputs, K each


def count_flops_file(path: str | os.PathLike[str]) -> list[LayerFlops]:
    """Per-node MACs of the Conv, ConvTranspose, Gemm and MatMul nodes of an ONNX file, in run order.

    Raises:
        ModelError: the file cannot be opened by onnxruntime or has a non-static input shape.
    """
    p = Path(path)
    with tempfile.TemporaryDirectory(prefix="undemon-flops-") as tmp:
        opts = ort.SessionOptions()
        opts.graph_optimization_level = ort.GraphOptimizationLevel.ORT_DISABLE_ALL
        opts.intra_op_num_threads = 1
        opts.log_severity_level = 3
        opts.enable_profiling = True
        opts.profile_file_prefix = str(Path(tmp) / "flops")
        try:
            session = ort.InferenceSession(str(p), opts, providers=["CPUExecutionProvider"])
        except Exception as exc:  # noqa: BLE001 - onnxruntime raises its own exception types
            raise ModelError(f"{p}: not a readable ONNX model: {first_line(exc)}") from None
        feed = {}
        for inp in session.get_inputs():
            if not all(isinstance(d, int) and d > 0 for d in inp.shape):
                raise ModelError(f"{p}: input {inp.name} has no static shape ({inp.shape}) to count FLOPs on")
            feed[inp.name] = np.zeros(inp.shape, np.float32)
        session.run(None, feed)
        events = json.loads(Path(session.end_profiling()).read_text(encoding="utf-8"))
    layers = []
    for e in events:
        args = e.get("args", {})
        if (e.get("cat") != "Node" or not e.get("name", "").endswith("_kernel_time")
                or args.get("op_name") not in _COUNTED):
            continue
        inputs = [_shape(x) for x in args["input_type_shape"]]
        output = _shape(args["output_type_shape"][0])
        layers.append(LayerFlops(e["name"][:-len("_kernel_time")], args["op_name"],
                                 _macs(args["op_name"], inputs, output),
                                 output))
    return layers
