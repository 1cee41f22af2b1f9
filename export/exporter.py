"""Checkpoint -> ``disp.onnx`` + ``pose.onnx`` + ``model.json`` (fp32), checked against torch.

The checkpoint is loaded with ``torch.load(weights_only=True)`` (``undemon.train.checkpoint``):
it cannot run code. Every graph passes ``onnx.checker`` and matches torch within
rtol 1e-3 / atol 1e-5 in onnxruntime on random and real inputs before any file is written;
files are written atomically.
"""

from __future__ import annotations

import json
import os
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import onnx
import torch

import undemon
from undemon.atomic import atomic_write_bytes, atomic_write_text
from undemon.camera import Camera
from undemon.errors import BadInputError, ModelError, first_line
from undemon.export.check_inputs import random_input, real_frames
from undemon.export.equivalence import ATOL, RTOL, CheckRecord, compare_with_onnxruntime
from undemon.export.onnx_io import DEFAULT_OPSET, check_onnx, set_metadata, to_onnx
from undemon.export.wrappers import DispExport, PoseExport
from undemon.model_format import FORMAT_VERSION, MODEL_FILES, SUMMARY_FILE, ModelMetadata
from undemon.runtime.image import read_image
from undemon.runtime.motion import stack_pose_input
from undemon.runtime.writers import check_output_dir
from undemon.snippet import target_index
from undemon.train.checkpoint import build_networks, file_sha256, load_checkpoint

__all__ = ["ExportResult", "export_checkpoint", "MODEL_JSON"]

MODEL_JSON = SUMMARY_FILE


@dataclass
class ExportResult:
    """What an export wrote and measured."""

    out_dir: Path
    files: list[Path]
    metadata: dict[str, ModelMetadata]
    checks: list[CheckRecord] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)


def _load_source(source: Path) -> tuple[dict, str, str]:
    """(state, SHA-256 of the checkpoint behind the weights, its file name) of a checkpoint file
    or of an exported model folder (its fp32 ONNX weights, summary and metadata)."""
    if source.is_dir():
        return _model_folder_state(source)
    return load_checkpoint(source), file_sha256(source), source.name


def _model_folder_state(folder: Path) -> tuple[dict, str, str]:
    """A checkpoint's fields rebuilt from a model folder: weights from ``disp.onnx`` and
    ``pose.onnx``, the options, step and baseline from ``model.json``, the camera from the depth
    network's metadata (pixels at its input size).

    Raises:
        ModelError: not a model folder, or its summary lacks a field the export needs.
    """
    from undemon.train.init_weights import load_init

    weights = load_init(folder)  # one-line ModelError for a folder that cannot give weights
    summary_path = folder / SUMMARY_FILE
    try:
        summary = json.loads(summary_path.read_text(encoding="utf-8"))
        meta = summary["files"]["disp"]["metadata"]
        camera = {"fx": float(meta["fx_px"]), "fy": float(meta["fy_px"]), "cx": float(meta["cx_px"]),
                  "cy": float(meta["cy_px"]), "width": int(meta["input_width"]), "height": int(meta["input_height"])}
        state = {"step": int(summary.get("step", 0)), "config": dict(summary["config"]),
                 "disp_net": weights.disp_state, "pose_net": weights.pose_state, "camera": camera,
                 "baseline_m": float(summary["baseline_m"])}
    except (KeyError, TypeError, ValueError) as exc:
        raise ModelError(f"{summary_path}: lacks what an export needs ({type(exc).__name__}: {exc})") from None
    return state, str(summary.get("checkpoint_sha256", "")), str(summary.get("checkpoint", folder.name))


def _camera(state: dict, path: Path) -> Camera:
    cam = state["camera"]
    try:
        camera = Camera(float(cam["fx"]), float(cam["fy"]), float(cam["cx"]), float(cam["cy"]),
                        int(cam["width"]), int(cam["height"]), source="checkpoint training camera")
    except (KeyError, TypeError, ValueError):
        raise ModelError(f"{path}: checkpoint camera must hold fx, fy, cx, cy, width, height") from None
    if not (camera.fx > 0 and camera.fy > 0 and camera.width > 0 and camera.height > 0):
        raise ModelError(f"{path}: checkpoint camera has non-positive values: {cam}")
    return camera


def _load_networks(state: dict, path: Path) -> tuple[torch.nn.Module, torch.nn.Module]:
    try:
        disp, pose = build_networks(state["config"])
        disp.load_state_dict(state["disp_net"])
        pose.load_state_dict(state["pose_net"])
    except (RuntimeError, ValueError, TypeError, KeyError) as exc:
        raise ModelError(f"{path}: weights do not fit the networks its config describes: "
                         f"{first_line(' '.join(str(exc).split()))}") from None
    return disp.eval(), pose.eval()


def _metadata(kind: str, height: int, width: int, camera: Camera, state: dict, sha: str) -> ModelMetadata:
    cam = camera.scaled(width, height)
    snippet = int(state["config"]["snippet"])
    return ModelMetadata(kind=kind, format_version=FORMAT_VERSION, input_height=height, input_width=width,
                         snippet=snippet, target_index=target_index(snippet), baseline_m=float(state["baseline_m"]),
                         fx_px=cam.fx, fy_px=cam.fy, cx_px=cam.cx, cy_px=cam.cy, checkpoint_sha256=sha,
                         precision="fp32", undemon_version=undemon.__version__,
                         flip_about=str(state["config"].get("flip_about", "centre")))


def _input_size(config: dict, height: int | None, width: int | None) -> tuple[int, int]:
    """The depth network's input (height, width): the training size where not given; BadInputError
    unless both are positive multiples of 128."""
    height = int(config["height"]) if height is None else int(height)
    width = int(config["width"]) if width is None else int(width)
    if height <= 0 or width <= 0 or height % 128 or width % 128:
        raise BadInputError(f"--height/--width must be positive multiples of 128, got {height}x{width}")
    return height, width


def _onnx_model(kind: str, module: torch.nn.Module, in_name: str, out_names: Sequence[str],
                shape: tuple[int, int, int, int], camera: Camera, state: dict, sha: str, origin: str,
                opset: int) -> tuple[onnx.ModelProto, ModelMetadata, bytes]:
    """(graph, metadata, serialised file) of one network traced at input ``shape`` [1, C, H, W],
    with its metadata set and past the checker (ModelError otherwise)."""
    model = to_onnx(module, torch.from_numpy(random_input(shape, seed=1)), in_name, out_names, opset)
    meta = _metadata(kind, shape[2], shape[3], camera, state, sha)
    set_metadata(model, meta.to_props(), doc=f"undemon {kind} network from {origin} (step {state['step']})")
    check_onnx(model, MODEL_FILES[kind])
    return model, meta, model.SerializeToString()


def _check_inputs(kind: str, shape: tuple[int, int, int, int], check_images: Sequence[str | os.PathLike[str]],
                  snippet: int, notes: list[str]) -> list[tuple[str, np.ndarray]]:
    """(label, input [1, C, H, W]) pairs for one network's equivalence check: a random input, then
    real frames (2 images for the depth network, a snippet for the pose network) where there are any."""
    inputs = [("random", random_input(shape, seed=2))]
    real = real_frames(check_images, snippet if kind == "pose" else 1, shape[2], shape[3])
    if real is not None:
        label, frames = real
        if kind == "disp":
            inputs += [(f"{label} {i}", f[None]) for i, f in enumerate(frames[:2])]
        else:
            inputs.append((label, stack_pose_input(frames[:snippet], target_index(snippet))))
    elif kind == "disp":
        notes.append("no real check input (no --check-image and no synthetic generator): random only")
    return inputs


def export_checkpoint(checkpoint: str | os.PathLike[str], out_dir: str | os.PathLike[str], *,
                      height: int | None = None, width: int | None = None, with_right: bool = False,
                      check_images: Sequence[str | os.PathLike[str]] = (), opset: int = DEFAULT_OPSET,
                      rtol: float = RTOL, atol: float = ATOL,
                      log: Callable[[str], None] = lambda _msg: None) -> ExportResult:
    """Export a training checkpoint to an ONNX model folder.

    Args:
        checkpoint: an undemon checkpoint (``save_checkpoint``), or an exported model folder (its
            fp32 weights, e.g. to run the bundled model at another input size).
        out_dir: folder for ``disp.onnx``, ``pose.onnx`` and ``model.json`` (created).
        height, width: depth-network input size (multiples of 128; default: the training size).
            The pose network has a fixed size (its FC layer) and keeps the training size.
        with_right: also output the right disparity ``disp_right``.
        check_images: image files for the real-input equivalence check (default: synthetic frames
            when ``undemon.data.synth`` is installed).
        log: receives one-line progress notes.

    Raises:
        ModelError: unreadable checkpoint, weights that do not fit, a graph that fails the checker
            or differs from torch. BadInputError: bad size or check image. OutputError: ``out_dir``
            cannot be written.
    """
    ckpt = Path(checkpoint)
    out = Path(out_dir)
    state, sha, origin = _load_source(ckpt)
    config = state["config"]
    train_h, train_w = int(config["height"]), int(config["width"])
    height, width = _input_size(config, height, width)
    check_output_dir(out)
    for image in check_images:  # a bad --check-image fails before the conversions
        read_image(image)
    camera = _camera(state, ckpt)
    disp_net, pose_net = _load_networks(state, ckpt)
    snippet = int(config["snippet"])
    result = ExportResult(out, [], {})
    if (height, width) != (train_h, train_w):
        result.notes.append(f"pose.onnx keeps the training size {train_h}x{train_w} (its FC layer fixes it)")
    disp_module = DispExport(disp_net, with_right)
    pose_module = PoseExport(pose_net)
    specs = [("disp", disp_module, "image", disp_module.output_names, (1, 3, height, width)),
             ("pose", pose_module, "snippet", pose_module.output_names, (1, 3 * snippet, train_h, train_w))]
    payloads: dict[str, bytes] = {}
    for kind, module, in_name, out_names, shape in specs:
        t0 = time.perf_counter()
        model, meta, data = _onnx_model(kind, module, in_name, out_names, shape, camera, state, sha, origin, opset)
        inputs = _check_inputs(kind, shape, check_images, snippet, result.notes)
        records = compare_with_onnxruntime(MODEL_FILES[kind], module, data, inputs, rtol, atol)
        result.checks += records
        result.metadata[kind] = meta
        payloads[kind] = data
        worst = max(r.max_abs_diff for r in records)
        log(f"{MODEL_FILES[kind]}: {shape[2]}x{shape[3]}, {len(model.graph.node)} nodes, onnxruntime == torch on "
            f"{len(records)} inputs (max |diff| {worst:.2e}) [{time.perf_counter() - t0:.1f} s]")
    _write_onnx_files(out, payloads, result)
    summary = _summary(origin, state, sha, payloads, result, rtol, atol)
    atomic_write_text(out / MODEL_JSON, json.dumps(summary, indent=2) + "\n")
    result.files.append(out / MODEL_JSON)
    return result


def _write_onnx_files(out: Path, payloads: dict[str, bytes], result: ExportResult) -> None:
    """Write each network's ONNX file (``payloads``: kind -> bytes) atomically, added to ``result.files``."""
    for kind, data in payloads.items():
        path = out / MODEL_FILES[kind]
        atomic_write_bytes(path, data)
        result.files.append(path)


def _summary(origin: str, state: dict, sha: str, payloads: dict[str, bytes], result: ExportResult,
             rtol: float, atol: float) -> dict[str, object]:
    import hashlib

    files = {}
    for kind, data in payloads.items():
        model = onnx.load_from_string(data)
        dims = lambda vi: [d.dim_value for d in vi.type.tensor_type.shape.dim]  # noqa: E731
        files[kind] = {"file": MODEL_FILES[kind], "sha256": hashlib.sha256(data).hexdigest(), "bytes": len(data),
                       "inputs": {i.name: dims(i) for i in model.graph.input},
                       "outputs": {o.name: dims(o) for o in model.graph.output},
                       "opset": max(o.version for o in model.opset_import if o.domain in ("", "ai.onnx")),
                       "parameters": int(sum(np.prod(t.dims) for t in model.graph.initializer)),
                       "metadata": result.metadata[kind].to_props()}
    return {"format": "undemon-model", "format_version": FORMAT_VERSION, "undemon_version": undemon.__version__,
            "checkpoint": origin, "checkpoint_sha256": sha, "step": int(state["step"]),
            "config": {k: state["config"][k] for k in sorted(state["config"])
                       if isinstance(state["config"][k], (int, float, str, bool))},
            "baseline_m": float(state["baseline_m"]), "precision": "fp32", "files": files,
            "equivalence": {"rtol": rtol, "atol": atol, "checks": [r.as_dict() for r in result.checks]},
            "notes": result.notes}
