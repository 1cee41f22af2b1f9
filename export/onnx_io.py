"""torch module -> in-memory ONNX model with metadata; validation with ``onnx.checker``."""

from __future__ import annotations

import tempfile
import warnings
from collections.abc import Mapping, Sequence
from pathlib import Path

import onnx
import torch
from torch import nn

from undemon.errors import ModelError, first_line

__all__ = ["DEFAULT_OPSET", "to_onnx", "set_metadata", "check_onnx"]

DEFAULT_OPSET = 17


def to_onnx(module: nn.Module, example: torch.Tensor, input_name: str, output_names: Sequence[str],
            opset: int = DEFAULT_OPSET) -> onnx.ModelProto:
    """Trace ``module`` on ``example`` into an ONNX model with static shapes.

    Uses the TorchScript-based exporter (``dynamo=False``): fast, deterministic, opset 17
    without conversion; the graph holds only the named outputs.
    """
    if opset < 17:
        raise ValueError(f"opset must be >= 17, got {opset}")
    module = module.eval()
    with tempfile.TemporaryDirectory(prefix="undemon-export-") as tmp:
        path = Path(tmp) / "model.onnx"
        with warnings.catch_warnings(), torch.no_grad():
            warnings.simplefilter("ignore")  # legacy-exporter deprecation and tracer warnings
            torch.onnx.export(module, (example,), str(path), input_names=[input_name],
                              output_names=list(output_names), opset_version=opset, do_constant_folding=True,
                              dynamo=False)
        model = onnx.load(str(path))
    model.producer_name = "undemon-export"
    return model


def set_metadata(model: onnx.ModelProto, props: Mapping[str, str], doc: str = "") -> None:
    """Replace ``model.metadata_props`` with ``props`` (all strings) and set the doc string."""
    del model.metadata_props[:]
    onnx.helper.set_model_props(model, {str(k): str(v) for k, v in props.items()})
    if doc:
        model.doc_string = doc


def check_onnx(model: onnx.ModelProto, name: str) -> None:
    """``onnx.checker`` (full check with shape inference); ModelError on failure."""
    try:
        onnx.checker.check_model(model, full_check=True)
    except (onnx.checker.ValidationError, onnx.shape_inference.InferenceError) as exc:
        raise ModelError(f"{name}: exported graph fails onnx.checker: {first_line(exc)}") from None
