"""Test-time centring of the principal point for the pose network.

A network trained with the paper's flip augmentation, which mirrors each snippet about the image
centre, has seen the training camera with its principal point at cx and, mirrored, at W - 1 - cx.
It never sees K, so where cx is off centre (KITTI's, and the bundled model's, is 2.3 px left of
the centre at 256 wide) it can read the difference as a slight turn (benchmarks/training.md
section 15 measures how much, and where it does not help). Centring shifts every
frame of a window sideways by dx = (W - 1) / 2 - cx pixels (linear interpolation, edges repeated),
which puts the principal point on the centre, halfway between the two cameras it was trained on.

A shift relabels the pixel columns: every pixel keeps its ray, and the principal point moves to
cx + dx. The shifted frames are what the same camera, with its principal point on the centre,
sees from the same poses, so the motions the network returns need no turning back. (A shift looks
like a turn of the camera by atan(dx / fx) only to first order; motions turned back by it came out
sliding sideways by about that angle a step: benchmarks/test-time-2026-12-17-2330-heading.)
"""

from __future__ import annotations

import numpy as np

from undemon.camera import Camera
from undemon.runtime.mirror import map_columns

__all__ = ["centring_shift", "shift_columns"]


def centring_shift(camera: Camera) -> float:
    """Pixels to move the frames right so that ``camera``'s principal point lands on the image
    centre, (W - 1) / 2 with pixel centres at integers (negative: left)."""
    return (camera.width - 1) / 2.0 - float(camera.cx)


def shift_columns(frame: np.ndarray, dx: float, channels_last: bool = False) -> np.ndarray:
    """``frame`` (float32 [3, H, W], or [H, W, 3] with ``channels_last``) moved ``dx`` pixels right:
    pixel x takes the value at x - dx, by linear interpolation; columns whose source lies outside
    the image repeat the edge."""
    return map_columns(frame, 1.0, dx, channels_last, "shift_columns")
