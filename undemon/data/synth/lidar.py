"""Sparse "velodyne" points from a rendered depth map (numpy).

Pixels on 64 scan lines (elevations +2 .. -24.8 degrees, like an HDL-64E, mapped to image rows),
a random subset of columns on each (about 7 % of all pixels in total), keeping pixels with a
finite depth up to 120 m. Each is back-projected at its pixel centre with the rendered depth
and moved into the velodyne frame with the inverse of velo_to_cam (R_rect_00 = I here), so
P_rect_02 @ R_rect_00 @ Tr_velo_to_cam projects every point exactly onto its pixel.
"""

from __future__ import annotations

import numpy as np

from undemon.camera import Camera

__all__ = ["scan_pixels", "velodyne_points", "MAX_RANGE_M"]

MAX_RANGE_M = 120.0
_DENSITY = 0.07


def scan_pixels(camera: Camera, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """(rows, cols) int64 of the sampled pixels of one scan."""
    elevation = np.deg2rad(np.linspace(2.0, -24.8, 64))
    rows = np.unique(np.round(camera.cy - camera.fy * np.tan(elevation)).astype(np.int64))
    rows = rows[(rows >= 0) & (rows < camera.height)]
    if rows.size == 0:
        return np.zeros(0, np.int64), np.zeros(0, np.int64)
    keep = min(1.0, _DENSITY * camera.height / rows.size)
    mask = rng.random((rows.size, camera.width)) < keep
    r, c = np.nonzero(mask)
    return rows[r], c


def velodyne_points(depth: np.ndarray, reflectance: np.ndarray, camera: Camera, velo_to_cam: np.ndarray,
                    rng: np.random.Generator) -> np.ndarray:
    """[N, 4] float32 (x, y, z, reflectance) in the velodyne frame from a left depth map [H, W] (metres)."""
    rows, cols = scan_pixels(camera, rng)
    z = depth[rows, cols].astype(np.float64)
    ok = np.isfinite(z) & (z > 0) & (z <= MAX_RANGE_M)
    rows, cols, z = rows[ok], cols[ok], z[ok]
    cam = np.stack([(cols - camera.cx) / camera.fx * z, (rows - camera.cy) / camera.fy * z, z, np.ones_like(z)])
    velo = np.linalg.inv(velo_to_cam) @ cam
    out = np.empty((z.size, 4), np.float32)
    out[:, :3] = velo[:3].T
    out[:, 3] = reflectance[rows, cols]
    return out
