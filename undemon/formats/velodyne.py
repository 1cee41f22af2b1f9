"""KITTI velodyne scans: ``.bin`` files of float32 (x, y, z, reflectance) records.

Velodyne frame: x forward, y left, z up, metres; reflectance in [0, 1].
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from undemon.atomic import atomic_write_bytes
from undemon.errors import BadInputError

__all__ = ["read_velodyne", "write_velodyne"]


def read_velodyne(path: str | os.PathLike[str]) -> np.ndarray:
    """A velodyne ``.bin`` file -> [N, 4] float32 (x, y, z, reflectance)."""
    p = Path(path)
    if not p.is_file():
        raise BadInputError(f"{p}: velodyne file not found")
    data = p.read_bytes()
    if len(data) % 16:
        raise BadInputError(f"{p}: size {len(data)} bytes is not a multiple of 16 (float32 x y z r records)")
    return np.frombuffer(data, dtype="<f4").reshape(-1, 4).copy()


def write_velodyne(path: str | os.PathLike[str], points: np.ndarray) -> None:
    """Write [N, 4] (x, y, z, reflectance) or [N, 3] (reflectance 0) points as a ``.bin``, atomically."""
    pts = np.asarray(points, dtype=np.float32)
    if pts.ndim != 2 or pts.shape[1] not in (3, 4):
        raise BadInputError(f"{path}: velodyne points have shape {pts.shape}, expected [N, 4] or [N, 3]")
    if pts.shape[1] == 3:
        pts = np.concatenate([pts, np.zeros((pts.shape[0], 1), np.float32)], axis=1)
    atomic_write_bytes(path, np.ascontiguousarray(pts, dtype="<f4").tobytes())
