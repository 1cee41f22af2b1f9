"""Export networks with random weights: what a latency benchmark of a network size needs.

``export_random_init(config, camera, baseline_m, out_dir)`` builds the DispNet and PoseNet a
training ``config`` describes (``height``, ``width``, ``width_mult``, ``snippet``), with weights
from ``torch.manual_seed(seed)``, saves them as a checkpoint and exports it like a trained one.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import torch

from undemon.export.exporter import export_checkpoint
from undemon.train.checkpoint import build_networks, save_checkpoint

__all__ = ["export_random_init"]


def export_random_init(config: dict, camera: dict[str, float], baseline_m: float, checkpoint: Path, out_dir: Path,
                       seed: int = 0, log: Callable[[str], None] = lambda _m: None) -> Path:
    """Save a random-weight checkpoint of ``config`` at ``checkpoint`` and export it to ``out_dir``
    (fp32 files, ``model.json``); returns ``out_dir``."""
    torch.manual_seed(seed)
    disp, pose = build_networks(config)
    state = {"step": 0, "config": dict(config), "disp_net": disp.state_dict(), "pose_net": pose.state_dict(),
             "camera": dict(camera), "baseline_m": float(baseline_m)}
    ckpt = save_checkpoint(checkpoint, state)
    export_checkpoint(ckpt, out_dir, log=log)
    return out_dir
