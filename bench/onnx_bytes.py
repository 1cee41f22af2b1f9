"""Tiny ONNX models written as protobuf bytes by hand (no ``onnx`` package): the GEMM probes.

Only what short node chains need: ``ModelProto`` (ir_version, opset, graph), ``GraphProto``
(nodes, initializers, inputs, outputs), ``NodeProto`` (integer-list attributes), ``TensorProto`` (dims,
data type, raw data) and ``ValueInfoProto`` with a static tensor shape. Field numbers follow
``onnx/onnx.proto`` (IR version 8, opset 17).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

__all__ = ["gemm_model", "conv_model", "GEMM_KINDS"]

_FLOAT, _UINT8, _INT8, _INT32 = 1, 2, 3, 6
_DTYPES = {np.dtype(np.float32): _FLOAT, np.dtype(np.uint8): _UINT8, np.dtype(np.int8): _INT8,
           np.dtype(np.int32): _INT32}
#: "fp32": MatMul; "int8-integer": MatMulInteger (u8 x s8 -> s32); "int8-qdq": Q/DQ around MatMul
GEMM_KINDS = ("fp32", "int8-integer", "int8-qdq")


def _varint(value: int) -> bytes:
    out = bytearray()
    value &= (1 << 64) - 1
    while True:
        byte = value & 0x7F
        value >>= 7
        if value:
            out.append(byte | 0x80)
        else:
            out.append(byte)
            return bytes(out)


def _int(field: int, value: int) -> bytes:
    return _varint(field << 3) + _varint(value)


def _bytes(field: int, data: bytes) -> bytes:
    return _varint((field << 3) | 2) + _varint(len(data)) + data


def _str(field: int, text: str) -> bytes:
    return _bytes(field, text.encode())


def _tensor(name: str, array: np.ndarray) -> bytes:
    a = np.ascontiguousarray(array)
    dims = b"".join(_int(1, d) for d in a.shape)
    return dims + _int(2, _DTYPES[a.dtype]) + _str(8, name) + _bytes(9, a.astype(a.dtype.newbyteorder("<")).tobytes())


def _value_info(name: str, dtype: int, shape: Sequence[int]) -> bytes:
    dims = b"".join(_bytes(1, _int(1, d)) for d in shape)
    tensor_type = _int(1, dtype) + _bytes(2, dims)
    return _str(1, name) + _bytes(2, _bytes(1, tensor_type))


def _node(op: str, inputs: Sequence[str], outputs: Sequence[str], name: str,
          ints: dict[str, Sequence[int]] | None = None) -> bytes:
    attrs = b"".join(_bytes(5, _str(1, k) + _int(20, 7) + b"".join(_int(8, v) for v in vals))
                     for k, vals in (ints or {}).items())  # AttributeProto: name, type INTS (7), ints
    return (b"".join(_str(1, i) for i in inputs) + b"".join(_str(2, o) for o in outputs) + _str(3, name)
            + _str(4, op) + attrs)


def _model(nodes: list[bytes], inits: list[bytes], inputs: list[bytes], outputs: list[bytes]) -> bytes:
    graph = (b"".join(_bytes(1, n) for n in nodes) + _str(2, "gemm") + b"".join(_bytes(5, t) for t in inits)
             + b"".join(_bytes(11, v) for v in inputs) + b"".join(_bytes(12, v) for v in outputs))
    opset = _str(1, "") + _int(2, 17)
    return _int(1, 8) + _str(2, "undemon-bench") + _bytes(7, graph) + _bytes(8, opset)


def _qdq(x: str, w: np.ndarray) -> tuple[list[bytes], list[bytes]]:
    """Nodes and initializers that quantise ``x`` (uint8) and an int8 weight ``w``, both dequantised."""
    inits = [_tensor("w_q", w), _tensor("w_s", np.float32(0.01)), _tensor("w_z", np.int8(0)),
             _tensor("x_s", np.float32(1.0 / 255)), _tensor("x_z", np.uint8(0))]
    nodes = [_node("QuantizeLinear", [x, "x_s", "x_z"], ["x_q"], "qx"),
             _node("DequantizeLinear", ["x_q", "x_s", "x_z"], ["x_d"], "dqx"),
             _node("DequantizeLinear", ["w_q", "w_s", "w_z"], ["w_d"], "dqw")]
    return nodes, inits


def conv_model(kind: str, channels: int, height: int, width: int, seed: int = 0) -> bytes:
    """A 3x3 convolution (pads 1) of a [1, C, H, W] float input with C output channels.

    ``fp32``: float32 Conv; ``int8-qdq``: Q/DQ input and int8 weight around the Conv (onnxruntime
    turns it into QLinearConv, OpenVINO into an int8 convolution). 2 * C^2 * 9 * H * W FLOP.
    """
    rng = np.random.default_rng(seed)
    shape = (1, int(channels), int(height), int(width))
    io = ([_value_info("x", _FLOAT, shape)], [_value_info("y", _FLOAT, shape)])
    pads = {"pads": [1, 1, 1, 1]}
    if kind == "fp32":
        w = rng.standard_normal((channels, channels, 3, 3), dtype=np.float32) * np.float32(0.05)
        return _model([_node("Conv", ["x", "w"], ["y"], "conv", pads)], [_tensor("w", w)], *io)
    if kind == "int8-qdq":
        nodes, inits = _qdq("x", rng.integers(-127, 128, (channels, channels, 3, 3), dtype=np.int8))
        return _model(nodes + [_node("Conv", ["x_d", "w_d"], ["y"], "conv", pads)], inits, *io)
    raise ValueError(f"kind must be fp32 or int8-qdq, got {kind!r}")


def gemm_model(kind: str, n: int, seed: int = 0) -> bytes:
    """An ONNX model computing ``x @ W`` for an ``n x n`` input ``x`` and a constant ``n x n`` W.

    ``fp32``: float32 MatMul. ``int8-integer``: MatMulInteger, uint8 x int8 -> int32 (the kernel
    family behind onnxruntime's QLinearConv). ``int8-qdq``: float input, QuantizeLinear (uint8) ->
    DequantizeLinear -> MatMul with a DequantizeLinear int8 weight (what an int8 QDQ export holds;
    OpenVINO runs it as an int8 GEMM).
    """
    rng = np.random.default_rng(seed)
    n = int(n)
    if kind == "fp32":
        w = rng.standard_normal((n, n), dtype=np.float32)
        return _model([_node("MatMul", ["x", "w"], ["y"], "mm")], [_tensor("w", w)],
                      [_value_info("x", _FLOAT, (n, n))], [_value_info("y", _FLOAT, (n, n))])
    if kind == "int8-integer":
        w = rng.integers(-127, 128, (n, n), dtype=np.int8)
        return _model([_node("MatMulInteger", ["x", "w"], ["y"], "mm")], [_tensor("w", w)],
                      [_value_info("x", _UINT8, (n, n))], [_value_info("y", _INT32, (n, n))])
    if kind == "int8-qdq":
        nodes, inits = _qdq("x", rng.integers(-127, 128, (n, n), dtype=np.int8))
        return _model(nodes + [_node("MatMul", ["x_d", "w_d"], ["y"], "mm")], inits,
                      [_value_info("x", _FLOAT, (n, n))], [_value_info("y", _FLOAT, (n, n))])
    raise ValueError(f"kind must be one of {GEMM_KINDS}, got {kind!r}")
