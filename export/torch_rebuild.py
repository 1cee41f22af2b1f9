"""The PyTorch export module of an exported ONNX file, rebuilt from the file's own weights.

Used to time PyTorch eager on exactly the network an ONNX file holds: the network config comes
from the export's ``model.json`` beside the file, the weights from the file's initializers
(which keep their torch names; ``undemon.train.init_weights.onnx_state_dict``).
"""

from __future__ import annotations

import json
from pathlib import Path

import torch

from undemon.export.wrappers import DispExport, PoseExport
from undemon.model_format import SUMMARY_FILE
from undemon.train.checkpoint import build_networks
from undemon.train.init_weights import onnx_state_dict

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
    state = onnx_state_dict(path)
    net.load_state_dict(state, strict=True)
    return (DispExport(net) if kind == "disp" else PoseExport(net)).eval()
