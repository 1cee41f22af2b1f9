"""Point clouds: back-projection of depth maps, binary PLY output, a bounded voxel map.

Pixel (u, v) = (column, row) with pixel centres at integer coordinates (KITTI); camera
coordinates x right, y down, z forward, metres: X = (u - cx) Z / fx, Y = (v - cy) Z / fy.
"""

from __future__ import annotations

import os

import numpy as np

from undemon.atomic import atomic_open
from undemon.camera import Camera
from undemon.errors import BadInputError

__all__ = ["depth_to_points", "write_ply", "VoxelMap"]


def depth_to_points(depth_m: np.ndarray, camera: Camera, rgb: np.ndarray | None = None, *, stride: int = 1,
                    max_depth_m: float | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Camera-frame points of the valid pixels of ``depth_m`` (H, W).

    Args:
        camera: intrinsics at the depth map's resolution.
        rgb: (H, W, 3) uint8 colours (None: grey).
        stride: keep every ``stride``-th row and column.
        max_depth_m: drop points farther than this.

    Returns:
        xyz [N, 3] float32 metres and colours [N, 3] uint8.
    """
    h, w = depth_m.shape
    if (camera.width, camera.height) != (w, h):
        camera = camera.scaled(w, h)
    vs, us = np.mgrid[0:h:stride, 0:w:stride]
    z = depth_m[::stride, ::stride].astype(np.float64)
    keep = np.isfinite(z) & (z > 0)
    if max_depth_m is not None:
        keep &= z <= max_depth_m
    z, us, vs = z[keep], us[keep], vs[keep]
    xyz = np.stack([(us - camera.cx) * z / camera.fx, (vs - camera.cy) * z / camera.fy, z], axis=1)
    if rgb is None:
        colours = np.full((len(z), 3), 200, np.uint8)
    else:
        if rgb.shape[:2] != (h, w):
            raise BadInputError(f"colour image {rgb.shape[:2]} does not match the depth map {(h, w)}")
        colours = np.ascontiguousarray(rgb[::stride, ::stride][keep][:, :3], dtype=np.uint8)
    return xyz.astype(np.float32), colours


def write_ply(path: str | os.PathLike[str], xyz: np.ndarray, rgb: np.ndarray) -> None:
    """Binary little-endian PLY with float32 x, y, z and uchar red, green, blue; written atomically."""
    n = len(xyz)
    if rgb.shape != (n, 3) or xyz.shape != (n, 3):
        raise ValueError(f"write_ply: xyz {xyz.shape} and rgb {rgb.shape} must both be [N, 3]")
    vertex = np.empty(n, dtype=[("x", "<f4"), ("y", "<f4"), ("z", "<f4"), ("red", "u1"), ("green", "u1"),
                                ("blue", "u1")])
    vertex["x"], vertex["y"], vertex["z"] = xyz[:, 0], xyz[:, 1], xyz[:, 2]
    vertex["red"], vertex["green"], vertex["blue"] = rgb[:, 0], rgb[:, 1], rgb[:, 2]
    header = ("ply\nformat binary_little_endian 1.0\ncomment written by undemon\n"
              f"element vertex {n}\nproperty float x\nproperty float y\nproperty float z\n"
              "property uchar red\nproperty uchar green\nproperty uchar blue\nend_header\n")
    with atomic_open(path, "wb") as handle:
        handle.write(header.encode("ascii"))
        handle.write(vertex.tobytes())


_BITS = 21
_OFFSET = 1 << (_BITS - 1)


class VoxelMap:
    """Fuses coloured points into voxels of ``voxel_m`` metres (mean position and colour per voxel).

    Memory is bounded: at most ``max_voxels`` voxels; points that would open a voxel beyond the cap
    are dropped and counted in ``dropped``. Voxel indices are kept within +-2^20 per axis.
    """

    def __init__(self, voxel_m: float, max_voxels: int = 1_000_000) -> None:
        if not voxel_m > 0:
            raise BadInputError(f"voxel size must be > 0 metres, got {voxel_m}")
        self.voxel_m = float(voxel_m)
        self.max_voxels = int(max_voxels)
        self._keys = np.empty(0, np.int64)  # sorted
        self._sums = np.empty((0, 6), np.float64)  # x, y, z, r, g, b
        self._counts = np.empty(0, np.int64)
        self.dropped = 0

    def __len__(self) -> int:
        return len(self._keys)

    def add(self, xyz: np.ndarray, rgb: np.ndarray) -> None:
        """Add world points [N, 3] (metres) with colours [N, 3] uint8."""
        if len(xyz) == 0:
            return
        idx = np.floor(np.asarray(xyz, np.float64) / self.voxel_m).astype(np.int64) + _OFFSET
        inside = np.all((idx >= 0) & (idx < (1 << _BITS)), axis=1)
        self.dropped += int(len(idx) - np.count_nonzero(inside))
        idx, xyz, rgb = idx[inside], np.asarray(xyz, np.float64)[inside], np.asarray(rgb, np.float64)[inside]
        keys = (idx[:, 0] << (2 * _BITS)) | (idx[:, 1] << _BITS) | idx[:, 2]
        ukeys, inverse = np.unique(keys, return_inverse=True)
        sums = np.zeros((len(ukeys), 6))
        np.add.at(sums, inverse, np.concatenate([xyz, rgb], axis=1))
        counts = np.bincount(inverse, minlength=len(ukeys)).astype(np.int64)
        pos = np.searchsorted(self._keys, ukeys)
        found = (pos < len(self._keys)) & (self._keys[np.minimum(pos, len(self._keys) - 1)] == ukeys) \
            if len(self._keys) else np.zeros(len(ukeys), bool)
        self._sums[pos[found]] += sums[found]
        self._counts[pos[found]] += counts[found]
        new = ~found
        room = max(0, self.max_voxels - len(self._keys))
        if np.count_nonzero(new) > room:
            new_idx = np.flatnonzero(new)
            self.dropped += int(counts[new_idx[room:]].sum())
            new[new_idx[room:]] = False
        if np.any(new):
            keys_all = np.concatenate([self._keys, ukeys[new]])
            order = np.argsort(keys_all, kind="stable")
            self._keys = keys_all[order]
            self._sums = np.concatenate([self._sums, sums[new]])[order]
            self._counts = np.concatenate([self._counts, counts[new]])[order]

    def points(self) -> tuple[np.ndarray, np.ndarray]:
        """Voxel means: xyz [M, 3] float32 metres and colours [M, 3] uint8."""
        if not len(self._keys):
            return np.empty((0, 3), np.float32), np.empty((0, 3), np.uint8)
        mean = self._sums / self._counts[:, None]
        return mean[:, :3].astype(np.float32), np.clip(np.rint(mean[:, 3:]), 0, 255).astype(np.uint8)
