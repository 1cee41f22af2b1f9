"""`undemon-infer` runs as a real process where torch cannot be imported."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import cv2
import numpy as np

from torch_blocker import BLOCK_TORCH

INFER_WITHOUT_TORCH = BLOCK_TORCH + """
from undemon.cli.infer import main
sys.argv[0] = "undemon-infer"
main()
"""


def test_depth_in_a_process_without_torch(tiny_model_dir: Path, tmp_path: Path) -> None:
    cv2.imwrite(str(tmp_path / "img.png"), np.random.default_rng(0).integers(0, 256, (90, 160, 3), dtype=np.uint8))
    proc = subprocess.run([sys.executable, "-c", INFER_WITHOUT_TORCH, "depth", str(tmp_path / "img.png"), "--out",
                           str(tmp_path / "out"), "--model", str(tiny_model_dir), "--threads", "1"],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert "depth: 1 image," in proc.stdout and "camera: model training camera" in proc.stderr
    assert np.load(tmp_path / "out" / "img_depth.npy").shape == (90, 160)
    bad = subprocess.run([sys.executable, "-c", INFER_WITHOUT_TORCH, "depth", str(tmp_path / "nope.png")],
                         capture_output=True, text=True, timeout=120)
    assert bad.returncode == 2 and bad.stderr.strip() == f"error: {tmp_path / 'nope.png'}: input not found"


def test_odometry_of_every_method_in_a_process_without_torch(tmp_path: Path) -> None:
    """The geometric methods (cv2, the depth network) and the pose network run where torch cannot be imported."""
    sequence = Path(__file__).resolve().parents[2] / "samples" / "sequence"
    for method in ("auto", "geometric", "network"):
        proc = subprocess.run([sys.executable, "-c", INFER_WITHOUT_TORCH, "odometry", str(sequence), "--out",
                               str(tmp_path / method), "--method", method, "--threads", "1"],
                              capture_output=True, text=True, timeout=300)
        assert proc.returncode == 0, proc.stderr
        assert "odometry: 20 frames" in proc.stdout and "steps: " in proc.stderr
