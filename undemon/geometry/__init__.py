"""Camera geometry for training (PyTorch): intrinsics per pyramid level, disparity <-> depth,
pose vector <-> matrix, stereo and temporal differentiable warps, analytic plane views.

Conventions: disparity is a fraction of image width; depth in metres; pose vectors
(tx, ty, tz, rx, ry, rz) with R = Rz Ry Rx; T_{t->s} maps camera-t points into camera s;
pixel centres at integer coordinates (``warp`` module docstring).
"""

from undemon.geometry.disparity import depth_to_disparity, disparity_to_depth
from undemon.geometry.intrinsics import intrinsics_pyramid, scale_intrinsics
from undemon.geometry.plane import render_plane
from undemon.geometry.pose import euler_to_matrix, mat_to_pose_vec, matrix_to_euler, pose_vec_to_mat
from undemon.geometry.warp import horizontal_warp, inverse_warp, reconstruct_left, reconstruct_right

__all__ = [
    "scale_intrinsics", "intrinsics_pyramid",
    "disparity_to_depth", "depth_to_disparity",
    "euler_to_matrix", "matrix_to_euler", "pose_vec_to_mat", "mat_to_pose_vec",
    "horizontal_warp", "reconstruct_left", "reconstruct_right", "inverse_warp",
    "render_plane",
]
