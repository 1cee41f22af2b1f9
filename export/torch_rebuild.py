"""The PyTorch export module of an exported ONNX file, rebuilt from the file's own weights.

Used to time PyTorch eager on exactly the network an ONNX file holds: the network config comes
from the export's ``model.json`` beside the file, the weights from the file's initializers
(which keep their torch names).
"""

from __future__ import annotations

import json
from pathlib import Path

import onnx
import torch
from onnx import numpy_helper

from undemon.export.wrappers import DispExport, PoseExport
from undemon.model_format import SUMMARY_FILE
from undemon.train.checkpoint import build_networks

__all__ = ["torch_module"]


def torch_module(kind: str, path: Path) -> torch.nn.Module:
    """The ``DispExport`` / ``PoseExport`` module (eval mode) with the weights stored in ``path``.

    Raises:
        ValueError: no ``model.json`` beside the file; RuntimeError: weights that do not fit.
    """
    summary = path.parent / SUMMARY_FILE
    if not summary.is_file():
        raise ValueError(f"no {SUMMARY_FILE} beside {path.name} (its network config is needed)")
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
