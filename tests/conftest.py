"""Shared fixtures. Session-scoped ones are built once per test run: treat them as read-only."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent / "helpers"))  # `from cli_checks import ...` in test modules

#: the tiny network used across the suite: 1/16 width, channel floor 4, 128x256, 3-frame snippets
TINY_CONFIG = {"height": 128, "width": 256, "width_mult": 0.0625, "min_channels": 4, "snippet": 3}
#: its training camera (pixels at 128x256) and stereo baseline (metres)
TINY_CAMERA = {"fx": 180.0, "fy": 175.0, "cx": 127.0, "cy": 63.0, "width": 256, "height": 128}
TINY_BASELINE_M = 0.54


@pytest.fixture(scope="session")
def tiny_spec() -> dict:
    """``{"config", "camera", "baseline_m"}`` of the tiny model (copies; safe to modify)."""
    return {"config": dict(TINY_CONFIG), "camera": dict(TINY_CAMERA), "baseline_m": TINY_BASELINE_M}


@pytest.fixture(scope="session")
def tiny_checkpoint(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A random-weight checkpoint of ``TINY_CONFIG`` saved with ``save_checkpoint``."""
    import torch

    from undemon.train.checkpoint import build_networks, save_checkpoint

    torch.manual_seed(0)
    disp, pose = build_networks(TINY_CONFIG)
    state = {"step": 3, "config": dict(TINY_CONFIG), "disp_net": disp.state_dict(), "pose_net": pose.state_dict(),
             "camera": dict(TINY_CAMERA), "baseline_m": TINY_BASELINE_M}
    return save_checkpoint(tmp_path_factory.mktemp("tiny_ckpt") / "tiny.pt", state)


@pytest.fixture(scope="session")
def tiny_model_dir(tiny_checkpoint: Path, tmp_path_factory: pytest.TempPathFactory) -> Path:
    """``undemon-export`` of ``tiny_checkpoint``: a folder with disp.onnx, pose.onnx, model.json."""
    from undemon.export import export_checkpoint

    out = tmp_path_factory.mktemp("tiny_model")
    export_checkpoint(tiny_checkpoint, out)
    return out
