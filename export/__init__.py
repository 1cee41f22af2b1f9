"""Checkpoint -> ONNX export (torch, onnx): wrappers, metadata, equivalence check."""

from undemon.export.exporter import ExportResult, export_checkpoint

__all__ = ["ExportResult", "export_checkpoint"]
