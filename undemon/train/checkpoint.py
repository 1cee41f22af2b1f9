"""Training checkpoints: plain containers only, safe to load with ``torch.load(weights_only=True)``.

Layout (CONTRIBUTING.md): ``{"format": "undemon-checkpoint", "format_version": 1, "step", "config",
"disp_net", "pose_net", "optimizer", "scheduler", "rng", "camera", "baseline_m"}``. Written
atomically (temp file + rename), so an interrupted save never replaces a good checkpoint.
"""

from __future__ import annotations

import os
import pickle
import warnings
from pathlib import Path
from typing import Any

import torch

from undemon.atomic import atomic_path
from undemon.errors import ModelError, first_line
from undemon.model_format import file_sha256  # the export records the source checkpoint's hash
from undemon.nets import DispNet, PoseNet
from undemon.nets.pose_net import OUTPUT_SCALE

__all__ = ["CHECKPOINT_FORMAT", "CHECKPOINT_VERSION", "save_checkpoint", "load_checkpoint", "build_networks",
           "file_sha256"]

CHECKPOINT_FORMAT = "undemon-checkpoint"
CHECKPOINT_VERSION = 1
REQUIRED_KEYS = ("format", "format_version", "step", "config", "disp_net", "pose_net", "camera", "baseline_m")
REQUIRED_CONFIG = ("height", "width", "width_mult", "snippet")
_ZIP_MAGIC = b"PK\x03\x04"  # torch.save's format; legacy files are pickles (first byte 0x80)


def save_checkpoint(path: str | os.PathLike[str], state: dict[str, Any]) -> Path:
    """Write ``state`` (plus the format tag) to ``path`` atomically; returns the path."""
    payload = {"format": CHECKPOINT_FORMAT, "format_version": CHECKPOINT_VERSION, **state}
    missing = [k for k in REQUIRED_KEYS if k not in payload]
    if missing:
        raise ValueError(f"checkpoint state lacks {missing}")
    with atomic_path(path) as tmp:
        torch.save(payload, tmp)
    return Path(path)


def load_checkpoint(path: str | os.PathLike[str]) -> dict[str, Any]:
    """Load and validate a checkpoint without running any code from it (``weights_only=True``).

    Raises:
        ModelError: missing file, not a checkpoint, truncated, unsafe (pickle with code), wrong
            format or a newer format version.
    """
    p = Path(path)
    if not p.is_file():
        raise ModelError(f"{p}: checkpoint not found")
    if p.stat().st_size == 0:
        raise ModelError(f"{p}: checkpoint is empty (0 bytes)")
    with open(p, "rb") as handle:
        magic = handle.read(4)
    if not (magic.startswith(_ZIP_MAGIC) or magic.startswith(b"\x80")):
        hint = " (an ONNX model? checkpoints are the .pt files of undemon-train)" if p.suffix == ".onnx" else ""
        raise ModelError(f"{p}: not a PyTorch checkpoint (neither a torch.save zip archive nor a pickle){hint}")
    try:
        with warnings.catch_warnings():  # torch warns about pickle protocols of foreign files
            warnings.simplefilter("ignore")
            state = torch.load(p, map_location="cpu", weights_only=True)
    except pickle.UnpicklingError as exc:
        raise ModelError(f"{p}: refused to load: the file holds objects other than weights "
                         f"(a checkpoint may not run code){_blocked(str(exc))}") from None
    except Exception as exc:  # noqa: BLE001 - torch raises many types for foreign or truncated files
        first = first_line(exc).split(". ")[0]
        raise ModelError(f"{p}: not a readable undemon checkpoint (truncated or another format): {first}") from None
    if not isinstance(state, dict) or state.get("format") != CHECKPOINT_FORMAT:
        raise ModelError(f"{p}: not an undemon checkpoint (no '{CHECKPOINT_FORMAT}' format tag)")
    version = state.get("format_version")
    if not isinstance(version, int) or version > CHECKPOINT_VERSION:
        raise ModelError(f"{p}: checkpoint format version {version!r} is newer than this undemon "
                         f"supports ({CHECKPOINT_VERSION}); upgrade undemon")
    missing = [k for k in REQUIRED_KEYS if k not in state]
    missing += [f"config.{k}" for k in REQUIRED_CONFIG if k not in state.get("config", {})]
    if missing:
        raise ModelError(f"{p}: checkpoint lacks {', '.join(missing)}")
    return state


def _blocked(message: str) -> str:
    """``: <what was blocked>`` from torch's weights-only refusal message (its useful line), or ""."""
    lines = [ln.strip() for ln in message.splitlines() if ln.strip()]
    useful = [ln for ln in lines if "GLOBAL" in ln or "Unsupported" in ln]
    return f": {first_line(useful[0])}" if useful else ""


def build_networks(config: dict[str, Any]) -> tuple[DispNet, PoseNet]:
    """The DispNet and PoseNet that a checkpoint ``config`` describes (random weights)."""
    disp = DispNet(width_mult=float(config["width_mult"]), min_channels=int(config.get("min_channels", 16)),
                   decoder_norm=str(config.get("decoder_norm", "none")))
    pose_width_mult = config.get("pose_width_mult")  # None (a TrainConfig default): same as width_mult
    pose = PoseNet(snippet=int(config["snippet"]), height=int(config["height"]), width=int(config["width"]),
                   width_mult=float(pose_width_mult if pose_width_mult is not None else config["width_mult"]),
                   translation_scale=float(config.get("pose_translation_scale", OUTPUT_SCALE)))
    return disp, pose


