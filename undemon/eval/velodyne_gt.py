"""Sparse ground-truth depth from velodyne scans (the Eigen-split protocol, docs/DESIGN.md section 9).

Convention (the one of monodepth's ``generate_depth_map``, which reproduces the KITTI MATLAB
devkit, and so of the published Eigen-split numbers):

1. keep the points with x >= 0 in the velodyne frame (forward; an approximation of "in front
   of the camera");
2. project with ``P_rect_02 @ R_rect_00 @ velo_to_cam`` (R_rect_00 padded to 4x4);
   the depth is the third homogeneous coordinate (camera z plus ``P_rect_02[2, 3]``, a few mm);
3. pixel = round(u) - 1, round(v) - 1 (``pixel_offset=1``): the devkit is MATLAB code with
   1-based pixel indices, so the published ground truth is one pixel up and to the left of a
   0-based projection; pass ``pixel_offset=0`` for the plain 0-based pixel whose centre is
   nearest to (u, v);
4. drop pixels outside the image, keep the minimum depth where several points land on one
   pixel, and set negative depths to 0.

monodepth finds duplicates with a ``sub2ind`` that mixes up some pixels at the right image
border; here duplicates are exact per pixel, which can only change border pixels.
"""

from __future__ import annotations

import numpy as np

from undemon.errors import BadInputError

__all__ = ["velodyne_projection_matrix", "velodyne_to_depth_map"]


def velodyne_projection_matrix(P_rect: np.ndarray, R_rect_00: np.ndarray, velo_to_cam: np.ndarray) -> np.ndarray:
    """[3, 4] matrix from homogeneous velodyne points to homogeneous pixels of the rectified camera.

    P_rect: [3, 4] rectified projection (P_rect_02 for the left colour camera), R_rect_00: [3, 3]
    rectifying rotation, velo_to_cam: [4, 4] (or [3, 4]) rigid transform velodyne -> camera 0.
    """
    P = np.asarray(P_rect, dtype=np.float64).reshape(3, 4)
    R = np.eye(4)
    R[:3, :3] = np.asarray(R_rect_00, dtype=np.float64).reshape(3, 3)
    V = np.asarray(velo_to_cam, dtype=np.float64)
    if V.shape == (3, 4):
        V = np.vstack([V, [0.0, 0.0, 0.0, 1.0]])
    if V.shape != (4, 4):
        raise BadInputError(f"velo_to_cam must be 4x4 or 3x4, got {V.shape}")
    return P @ R @ V


def velodyne_to_depth_map(points: np.ndarray, P_rect_02: np.ndarray, R_rect_00: np.ndarray,
                          velo_to_cam: np.ndarray, height: int, width: int,
                          pixel_offset: int = 1) -> np.ndarray:
    """[height, width] float32 depth in metres (0 = no point) from velodyne ``points``.

    points: [N, 4] (x forward, y left, z up in metres, reflectance) or [N, 3];
    height, width: the rectified image size (``S_rect_02`` = (width, height)). See the module
    docstring for the convention and ``pixel_offset``.
    """
    pts = np.asarray(points)
    if pts.ndim != 2 or pts.shape[1] not in (3, 4):
        raise BadInputError(f"velodyne points must be [N, 4] or [N, 3], got {pts.shape}")
    if height <= 0 or width <= 0:
        raise BadInputError(f"image size must be positive, got {width}x{height}")
    pts = pts[pts[:, 0] >= 0, :3].astype(np.float64)
    depth = np.zeros((height, width), dtype=np.float32)
    if pts.shape[0] == 0:
        return depth
    M = velodyne_projection_matrix(P_rect_02, R_rect_00, velo_to_cam)
    homo = np.hstack([pts, np.ones((pts.shape[0], 1))]) @ M.T
    z = homo[:, 2]
    with np.errstate(divide="ignore", invalid="ignore"):
        u = np.round(homo[:, 0] / z) - pixel_offset
        v = np.round(homo[:, 1] / z) - pixel_offset
    ok = np.isfinite(u) & np.isfinite(v) & (u >= 0) & (v >= 0) & (u < width) & (v < height)
    u, v, z = u[ok].astype(np.int64), v[ok].astype(np.int64), z[ok]
    flat = v * width + u
    # minimum depth per pixel: sort by (pixel, depth) and keep each pixel's first entry
    order = np.lexsort((z, flat))
    flat, z = flat[order], z[order]
    first = np.ones(flat.shape, dtype=bool)
    first[1:] = flat[1:] != flat[:-1]
    depth.reshape(-1)[flat[first]] = z[first]
    depth[depth < 0] = 0.0
    return depth
