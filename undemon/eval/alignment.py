"""Rigid / similarity alignment of point sets (Umeyama 1991) and small pose helpers (numpy)."""

from __future__ import annotations

import numpy as np

from undemon.errors import BadInputError

__all__ = ["umeyama", "as_poses", "rotation_angle"]


def as_poses(poses: np.ndarray, name: str = "poses") -> np.ndarray:
    """[N, 4, 4] float64 homogeneous poses from [N, 4, 4] or [N, 3, 4] (KITTI rows) input."""
    arr = np.asarray(poses, dtype=np.float64)
    if arr.ndim != 3 or arr.shape[1:] not in ((4, 4), (3, 4)):
        raise BadInputError(f"{name}: expected [N, 4, 4] or [N, 3, 4] poses, got shape {arr.shape}")
    if arr.shape[1] == 3:
        bottom = np.broadcast_to(np.array([0.0, 0.0, 0.0, 1.0]), (arr.shape[0], 1, 4))
        arr = np.concatenate([arr, bottom], axis=1)
    if not np.isfinite(arr).all():
        raise BadInputError(f"{name}: poses contain NaN or infinite values")
    return arr


def rotation_angle(R: np.ndarray) -> np.ndarray:
    """Rotation angle in radians of [..., 3, 3] rotation matrices (acos((trace - 1) / 2), clipped)."""
    R = np.asarray(R, dtype=np.float64)
    c = 0.5 * (np.trace(R, axis1=-2, axis2=-1) - 1.0)
    return np.arccos(np.clip(c, -1.0, 1.0))


def umeyama(src: np.ndarray, dst: np.ndarray, with_scale: bool) -> tuple[np.ndarray, np.ndarray, float]:
    """Least-squares (R, t, s) with dst ~ s * R @ src + t (Umeyama 1991).

    src, dst: [N, 3] corresponding points (metres), N >= 2. Returns R [3, 3] (a proper rotation,
    det +1), t [3] (metres) and s (1.0 unless ``with_scale``).
    """
    src = np.asarray(src, dtype=np.float64)
    dst = np.asarray(dst, dtype=np.float64)
    if src.ndim != 2 or src.shape[1] != 3 or src.shape != dst.shape:
        raise BadInputError(f"umeyama: expected two [N, 3] arrays of the same shape, got {src.shape} and {dst.shape}")
    n = src.shape[0]
    if n < 2:
        raise BadInputError(f"umeyama: need at least 2 points, got {n}")
    mu_s = src.mean(axis=0)
    mu_d = dst.mean(axis=0)
    xs = src - mu_s
    xd = dst - mu_d
    cov = xd.T @ xs / n
    U, D, Vt = np.linalg.svd(cov)
    S = np.eye(3)
    if np.linalg.det(U) * np.linalg.det(Vt) < 0:
        S[2, 2] = -1.0
    R = U @ S @ Vt
    s = 1.0
    if with_scale:
        var_s = float(np.mean(np.sum(xs ** 2, axis=1)))
        s = float(np.trace(np.diag(D) @ S) / var_s) if var_s > 0 else 1.0
    t = mu_d - s * R @ mu_s
    return R, t, s
