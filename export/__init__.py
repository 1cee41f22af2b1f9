"""Checkpoint -> ONNX export (torch, onnx): wrappers, metadata, equivalence check."""

from undemon.export.exporter import ExportResult, check_output_dir, export_checkpoint

__all__ = ["ExportResult", "export_checkpoint", "check_output_dir"]
