"""onnxruntime vs torch on the same inputs: the export fails loudly beyond rtol / atol."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import onnxruntime as ort
import torch
from torch import nn

from undemon.errors import ModelError
from undemon.runtime.session import session_options

__all__ = ["RTOL", "ATOL", "CheckRecord", "compare_with_onnxruntime"]

RTOL = 1e-3
ATOL = 1e-5


@dataclass(frozen=True)
class CheckRecord:
    """One comparison: the model, which input, the largest absolute difference and the worst
    ratio |ort - torch| / (atol + rtol |torch|) (<= 1 passes)."""

    model: str
    input: str
    max_abs_diff: float
    worst_ratio: float

    def as_dict(self) -> dict[str, object]:
        return {"model": self.model, "input": self.input, "max_abs_diff": self.max_abs_diff,
                "worst_ratio": self.worst_ratio}


def compare_with_onnxruntime(name: str, module: nn.Module, model_bytes: bytes,
                             inputs: Sequence[tuple[str, np.ndarray]], rtol: float = RTOL,
                             atol: float = ATOL) -> list[CheckRecord]:
    """Run ``module`` (torch, eval) and the ONNX model (onnxruntime, graph optimisation ALL, as
    the runtime uses it) on every (label, array) input and compare every output.

    Raises:
        ModelError: an output differs beyond ``atol + rtol * |torch|`` or is not finite.
    """
    session = ort.InferenceSession(model_bytes, sess_options=session_options(), providers=["CPUExecutionProvider"])
    in_name = session.get_inputs()[0].name
    out_names = [o.name for o in session.get_outputs()]
    records = []
    module = module.eval()
    for label, x in inputs:
        with torch.no_grad():
            ref = module(torch.from_numpy(np.ascontiguousarray(x, np.float32)))
        refs = [ref] if isinstance(ref, torch.Tensor) else list(ref)
        got = session.run(out_names, {in_name: np.ascontiguousarray(x, np.float32)})
        if len(refs) != len(got):
            raise ModelError(f"{name}: the graph has {len(got)} outputs {out_names}, the torch module {len(refs)}")
        max_abs, worst = 0.0, 0.0
        for out_name, r, g in zip(out_names, refs, got):
            r = r.numpy()
            if r.shape != g.shape:
                raise ModelError(f"{name}: output {out_name} has shape {g.shape} in onnxruntime, {r.shape} in torch")
            if not (np.isfinite(g).all() and np.isfinite(r).all()):
                raise ModelError(f"{name}: output {out_name} is not finite on the {label} input")
            diff = np.abs(g.astype(np.float64) - r.astype(np.float64))
            max_abs = max(max_abs, float(diff.max()))
            worst = max(worst, float((diff / (atol + rtol * np.abs(r.astype(np.float64)))).max()))
        records.append(CheckRecord(name, label, max_abs, worst))
        if worst > 1.0:
            raise ModelError(f"{name}: onnxruntime differs from torch on the {label} input beyond rtol {rtol:g} / "
                             f"atol {atol:g} (max |diff| {max_abs:.3g}); the export is not faithful")
    return records
