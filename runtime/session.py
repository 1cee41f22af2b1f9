"""onnxruntime sessions with explicit, reproducible settings (CPU)."""

from __future__ import annotations

import os
from pathlib import Path

import onnxruntime as ort

from undemon.errors import BadInputError, ModelError, first_line

__all__ = ["default_threads", "session_options", "open_session"]


def default_threads() -> int:
    """Intra-op threads used when none are given: the number of CPU cores."""
    return max(1, os.cpu_count() or 1)


def session_options(threads: int | None = None, spinning: bool = True) -> ort.SessionOptions:
    """Options: ``threads`` intra-op threads (default: all cores), 1 inter-op thread, graph
    optimisation ALL, sequential execution; ``spinning`` False stops the intra-op threads from
    spin-waiting for work after a run (they then leave the cores to other threads at once)."""
    if threads is not None and threads < 1:
        raise BadInputError(f"threads must be >= 1, got {threads}")
    opts = ort.SessionOptions()
    opts.intra_op_num_threads = int(threads) if threads else default_threads()
    opts.inter_op_num_threads = 1
    opts.graph_optimization_level = ort.GraphOptimizationLevel.ORT_ENABLE_ALL
    opts.execution_mode = ort.ExecutionMode.ORT_SEQUENTIAL
    opts.log_severity_level = 3  # errors only
    if not spinning:
        opts.add_session_config_entry("session.intra_op.allow_spinning", "0")
    return opts


def open_session(path: str | os.PathLike[str], threads: int | None = None,
                 spinning: bool = True) -> ort.InferenceSession:
    """An ``InferenceSession`` on the CPU for the ONNX file ``path``.

    Raises:
        ModelError: the file is missing, empty, truncated or not an ONNX model.
    """
    p = Path(path)
    if not p.is_file():
        raise ModelError(f"{p}: model file not found")
    if p.stat().st_size == 0:
        raise ModelError(f"{p}: model file is empty (0 bytes)")
    try:
        return ort.InferenceSession(str(p), sess_options=session_options(threads, spinning),
                                    providers=["CPUExecutionProvider"])
    except Exception as exc:  # noqa: BLE001 - onnxruntime raises its own pybind exception types
        raise ModelError(f"{p}: not a readable ONNX model (truncated or another format): {first_line(exc)}") from None
