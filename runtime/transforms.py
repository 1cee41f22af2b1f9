"""Rigid transforms in numpy: pose vectors <-> 4x4 matrices, inversion (torch-free).

A pose vector is (tx, ty, tz, rx, ry, rz): metres and radians, R = Rz(rz) @ Ry(ry) @ Rx(rx),
T = [[R, t], [0, 1]] mapping p -> R p + t. The same convention as ``undemon.geometry.pose``.
"""

from __future__ import annotations

import numpy as np

from undemon.errors import BadInputError

__all__ = ["euler_to_matrix", "pose_vec_to_mat", "invert_transform", "mean_transform", "mirror_transform"]

# x -> -x: the mirror of a left-right flipped image, as a transform of camera coordinates
MIRROR_X = np.diag([-1.0, 1.0, 1.0, 1.0])


def euler_to_matrix(angles: np.ndarray) -> np.ndarray:
    """Rotations [..., 3, 3] (float64) from Euler angles [..., 3] = (rx, ry, rz) radians; R = Rz Ry Rx."""
    a = np.asarray(angles, dtype=np.float64)
    if a.shape[-1:] != (3,):
        raise BadInputError(f"euler_to_matrix: angles must be [..., 3], got {a.shape}")
    cx, sx = np.cos(a[..., 0]), np.sin(a[..., 0])
    cy, sy = np.cos(a[..., 1]), np.sin(a[..., 1])
    cz, sz = np.cos(a[..., 2]), np.sin(a[..., 2])
    one, zero = np.ones_like(cx), np.zeros_like(cx)
    rx = np.stack([one, zero, zero, zero, cx, -sx, zero, sx, cx], -1).reshape(*a.shape[:-1], 3, 3)
    ry = np.stack([cy, zero, sy, zero, one, zero, -sy, zero, cy], -1).reshape(*a.shape[:-1], 3, 3)
    rz = np.stack([cz, -sz, zero, sz, cz, zero, zero, zero, one], -1).reshape(*a.shape[:-1], 3, 3)
    return rz @ ry @ rx


def pose_vec_to_mat(vec: np.ndarray) -> np.ndarray:
    """Transforms [..., 4, 4] (float64) from pose vectors [..., 6] = (tx, ty, tz, rx, ry, rz)."""
    v = np.asarray(vec, dtype=np.float64)
    if v.shape[-1:] != (6,):
        raise BadInputError(f"pose_vec_to_mat: vec must be [..., 6], got {v.shape}")
    out = np.zeros((*v.shape[:-1], 4, 4))
    out[..., :3, :3] = euler_to_matrix(v[..., 3:])
    out[..., :3, 3] = v[..., :3]
    out[..., 3, 3] = 1.0
    return out


def invert_transform(T: np.ndarray) -> np.ndarray:
    """Inverse of transforms [..., 4, 4] (float64; a general inverse, so also exact for
    transforms read from text files whose rotations are orthogonal only to rounding)."""
    T = np.asarray(T, dtype=np.float64)
    if T.shape[-2:] != (4, 4):
        raise BadInputError(f"invert_transform: T must be [..., 4, 4], got {T.shape}")
    return np.linalg.inv(T)


def mean_transform(transforms: np.ndarray) -> np.ndarray:
    """The mean [4, 4] of rigid transforms [k, 4, 4]: the mean translation (metres) and the
    rotation nearest to the mean rotation matrix (the chordal L2 mean; for two rotations less than
    180 degrees apart it is the midpoint of the arc between them)."""
    T = np.asarray(transforms, dtype=np.float64)
    if T.ndim != 3 or T.shape[1:] != (4, 4) or len(T) == 0:
        raise BadInputError(f"mean_transform: transforms must be [k, 4, 4] with k >= 1, got {T.shape}")
    u, _, vt = np.linalg.svd(T[:, :3, :3].sum(axis=0))
    fix = np.diag([1.0, 1.0, np.sign(np.linalg.det(u @ vt))])  # a rotation, never a reflection
    out = np.eye(4)
    out[:3, :3] = u @ fix @ vt
    out[:3, 3] = T[:, :3, 3].mean(axis=0)
    return out


def mirror_transform(T: np.ndarray) -> np.ndarray:
    """Transforms [..., 4, 4] seen in the left-right mirror (x -> -x): tx, ry and rz change sign.
    A motion estimated on mirrored images, mirrored back, is a motion of the original camera."""
    T = np.asarray(T, dtype=np.float64)
    if T.shape[-2:] != (4, 4):
        raise BadInputError(f"mirror_transform: T must be [..., 4, 4], got {T.shape}")
    return MIRROR_X @ T @ MIRROR_X
