"""Test-time centring of the principal point for the pose network.

A network trained with the paper's flip augmentation, which mirrors each snippet about the image
centre, has seen the training camera with its principal point at cx and, mirrored, at W - 1 - cx.
It never sees K, so where cx is off centre (KITTI's, and the bundled model's, is 2.3 px left of
the centre at 256 wide) it can read the difference as a slight turn (benchmarks/training.md
section 15 measures how much, and where it does not help). Centring shifts every
frame of a window sideways by dx = (W - 1) / 2 - cx pixels (linear interpolation, edges repeated),
which puts the principal point on the centre, halfway between the two cameras it was trained on.

A sideways shift of dx pixels is, to first order, what the camera would see turned about its y
axis by theta = atan(dx / fx): a point X in the camera becomes R X with R = Ry(theta). The network
then estimates each motion in the turned camera, R T R^-1, so ``uncentre`` turns it back:
T = R^-1 T' R.
"""

from __future__ import annotations

import math

import numpy as np

from undemon.camera import Camera
from undemon.runtime.mirror import map_columns

__all__ = ["centring_shift", "shift_columns", "centring_rotation", "uncentre"]


def centring_shift(camera: Camera) -> float:
    """Pixels to move the frames right so that ``camera``'s principal point lands on the image
    centre, (W - 1) / 2 with pixel centres at integers (negative: left)."""
    return (camera.width - 1) / 2.0 - float(camera.cx)


def shift_columns(frame: np.ndarray, dx: float, channels_last: bool = False) -> np.ndarray:
    """``frame`` (float32 [3, H, W], or [H, W, 3] with ``channels_last``) moved ``dx`` pixels right:
    pixel x takes the value at x - dx, by linear interpolation; columns whose source lies outside
    the image repeat the edge."""
    return map_columns(frame, 1.0, dx, channels_last, "shift_columns")


def centring_rotation(dx: float, fx: float) -> np.ndarray:
    """[3, 3] R = Ry(atan(dx / fx)): the turn of the camera that a shift of dx pixels imitates."""
    theta = math.atan2(float(dx), float(fx))
    c, s = math.cos(theta), math.sin(theta)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def uncentre(transforms: np.ndarray, rotation: np.ndarray) -> np.ndarray:
    """[..., 4, 4] motions estimated on shifted frames, turned back into the camera's own frame:
    R^-1 T R for each T (R from ``centring_rotation``)."""
    R = np.eye(4)
    R[:3, :3] = rotation
    return np.einsum("ij,...jk,kl->...il", R.T, np.asarray(transforms, dtype=np.float64), R)
