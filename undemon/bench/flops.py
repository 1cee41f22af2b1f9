"""FLOP count of an ONNX graph from its Conv / ConvTranspose / Gemm / MatMul shapes (onnx, numpy).

One multiply-accumulate (MAC) = 2 FLOP. Only these ops are counted (they are >99.9% of the
arithmetic of the undemon networks); elementwise ops, pooling and resizing are left out.
Int8 (QDQ) graphs are counted on their float structure: ``DequantizeLinear`` weights are
followed back to their initializers.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import onnx

from undemon.errors import ModelError

__all__ = ["LayerFlops", "count_flops", "count_flops_file"]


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


def _shapes(model: onnx.ModelProto) -> dict[str, tuple[int, ...]]:
    try:
        inferred = onnx.shape_inference.infer_shapes(model)
    except Exception as exc:  # onnx raises several error types
        raise ModelError(f"cannot infer the graph's shapes for a FLOP count: {exc}") from None
    shapes: dict[str, tuple[int, ...]] = {}
    for vi in list(inferred.graph.input) + list(inferred.graph.value_info) + list(inferred.graph.output):
        dims = tuple(d.dim_value for d in vi.type.tensor_type.shape.dim)
        if dims and all(d > 0 for d in dims):
            shapes[vi.name] = dims
    for t in model.graph.initializer:
        shapes[t.name] = tuple(t.dims)
    return shapes


def _weight_shape(name: str, shapes: dict[str, tuple[int, ...]], producers: dict[str, onnx.NodeProto]) -> tuple[int, ...] | None:
    """Shape of a weight, looking through DequantizeLinear / Identity (QDQ graphs)."""
    seen = 0
    while name not in shapes and name in producers and seen < 4:
        node = producers[name]
        if node.op_type not in ("DequantizeLinear", "Identity", "Transpose"):
            break
        name, seen = node.input[0], seen + 1
    return shapes.get(name)


def count_flops(model: onnx.ModelProto) -> list[LayerFlops]:
    """Per-node MACs of the graph's Conv, ConvTranspose, Gemm and MatMul nodes, in graph order.

    Raises:
        ModelError: the graph's shapes cannot be inferred, or a counted node lacks a static shape.
    """
    shapes = _shapes(model)
    producers = {o: n for n in model.graph.node for o in n.output}
    layers = []
    for node in model.graph.node:
        if node.op_type not in ("Conv", "ConvTranspose", "Gemm", "MatMul"):
            continue
        out = shapes.get(node.output[0])
        w = _weight_shape(node.input[1], shapes, producers)
        x = shapes.get(node.input[0])
        if out is None or w is None or x is None:
            raise ModelError(f"node {node.name or node.output[0]} ({node.op_type}) has no static shape")
        if node.op_type == "Conv":
            macs = int(np.prod(out)) * int(np.prod(w[1:]))  # out elements x (C_in / group) x kH x kW
        elif node.op_type == "ConvTranspose":
            macs = int(np.prod(x)) * int(np.prod(w[1:]))  # each input element scatters C_out/group x kH x kW
        else:
            k = x[-1]
            macs = int(np.prod(out)) * int(k)
        layers.append(LayerFlops(node.name or node.output[0], node.op_type, macs, tuple(out)))
    return layers


def count_flops_file(path: str | os.PathLike[str]) -> list[LayerFlops]:
    """``count_flops`` of an ONNX file (weights loaded, for the shapes only)."""
    p = Path(path)
    try:
        model = onnx.load(str(p), load_external_data=False)
    except Exception as exc:  # noqa: BLE001 - onnx raises DecodeError and others
        raise ModelError(f"{p}: not a readable ONNX model: {exc}") from None
    try:
        return count_flops(model)
    except ModelError as exc:
        raise ModelError(f"{p}: {exc}") from None
