"""The synthetic stereo rig: KITTI-like intrinsics scaled to the image size, 0.54 m baseline.

Camera 2 = left, camera 3 = right, rectified. Here camera 0 == camera 2 (P0 = P2 = [K | 0]) and
camera 1 == camera 3 (P1 = P3 = [K | (-fx * b, 0, 0)]), and R_rect_00 = I: "rectified camera 0
coordinates" are the left camera's coordinates. Intrinsics follow KITTI's (fx = fy = 721.5377 px,
cx = 609.5593, cy = 172.854 at 1242 x 375) scaled to width W and height H, so pixels are not square
unless W / H = 1242 / 375 (the monodepth convention of resizing KITTI to 512 x 256).
The velodyne (x forward, y left, z up) sits 0.27 m behind and 0.08 m above the left camera with
a small fixed misalignment, like KITTI's.
"""

from __future__ import annotations

import numpy as np

from undemon.camera import Camera

__all__ = ["BASELINE_M", "CAMERA_HEIGHT_M", "KITTI_SIZE", "synth_camera", "projection_matrices",
           "velo_to_cam", "cam_to_cam_calib"]

BASELINE_M = 0.54
"""Distance between the left and right camera centres, metres."""
CAMERA_HEIGHT_M = 1.65
"""Height of the cameras above the road, metres (road plane y = +1.65 in camera coordinates)."""
KITTI_SIZE = (1242, 375)
"""(width, height) that the KITTI reference intrinsics below belong to."""
_KITTI_K = (721.5377, 721.5377, 609.5593, 172.854)


def synth_camera(width: int, height: int) -> Camera:
    """Left-camera intrinsics at ``width`` x ``height``: KITTI's, scaled per axis."""
    fx, fy, cx, cy = _KITTI_K
    kw, kh = KITTI_SIZE
    return Camera(fx, fy, cx, cy, kw, kh, source="undemon-synth").scaled(width, height)


def projection_matrices(camera: Camera, baseline_m: float = BASELINE_M) -> tuple[np.ndarray, np.ndarray]:
    """(P2, P3): 3x4 rectified projections of the left and right camera, left-camera coordinates."""
    P2 = np.zeros((3, 4))
    P2[:, :3] = camera.matrix
    P3 = P2.copy()
    P3[0, 3] = -camera.fx * baseline_m
    return P2, P3


def _rot(axis: int, angle: float) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    i, j = [(1, 2), (2, 0), (0, 1)][axis]
    r = np.eye(3)
    r[i, i], r[i, j], r[j, i], r[j, j] = c, -s, s, c
    return r


def velo_to_cam() -> np.ndarray:
    """4x4 rigid transform from velodyne to left-camera (= camera 0) coordinates."""
    axes = np.array([[0.0, -1.0, 0.0], [0.0, 0.0, -1.0], [1.0, 0.0, 0.0]])  # velo x fwd, y left, z up
    tilt = _rot(0, np.deg2rad(-0.85)) @ _rot(1, np.deg2rad(0.43)) @ _rot(2, np.deg2rad(0.04))
    T = np.eye(4)
    T[:3, :3] = tilt @ axes
    T[:3, 3] = (-0.00407, -0.07632, -0.27178)
    return T


def cam_to_cam_calib(camera: Camera, baseline_m: float = BASELINE_M) -> dict[str, np.ndarray]:
    """The contents of a KITTI ``calib_cam_to_cam.txt`` for this rig (cameras 00..03, rectified = raw)."""
    P2, P3 = projection_matrices(camera, baseline_m)
    size = np.array([camera.width, camera.height], dtype=np.float64)
    calib: dict[str, np.ndarray] = {"corner_dist": np.array([9.95e-02])}
    for i in range(4):
        right = i % 2 == 1
        P = P3 if right else P2
        calib[f"S_{i:02d}"] = size
        calib[f"K_{i:02d}"] = camera.matrix
        calib[f"D_{i:02d}"] = np.zeros(5)
        calib[f"R_{i:02d}"] = np.eye(3)
        calib[f"T_{i:02d}"] = np.array([-baseline_m if right else 0.0, 0.0, 0.0])
        calib[f"S_rect_{i:02d}"] = size
        calib[f"R_rect_{i:02d}"] = np.eye(3)
        calib[f"P_rect_{i:02d}"] = P
    return calib
