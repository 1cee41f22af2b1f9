"""Trajectory files: KITTI odometry poses (12 numbers a line) and TUM (``t tx ty tz qx qy qz qw``).

A KITTI line is the row-major 3x4 [R|t] of camera i in the coordinates of camera 0 (x right,
y down, z forward, metres): the camera-to-world pose C_i with C_0 = I (docs/DESIGN.md section 8).
Quaternions are (qx, qy, qz, qw), Hamilton, unit norm, qw >= 0 on output.
"""

from __future__ import annotations

import os

import numpy as np

from undemon.atomic import atomic_write_text
from undemon.errors import BadInputError
from undemon.formats._text import floats, read_text

__all__ = ["read_kitti_poses", "write_kitti_poses", "format_kitti_pose_line", "format_tum_line", "stamp_text",
           "read_tum", "write_tum", "rotation_to_quaternion", "quaternion_to_rotation"]

PathLike = str | os.PathLike[str]
_SPEC = "%.9e"


def _as_poses(poses: np.ndarray, name: str = "poses") -> np.ndarray:
    """[N,4,4] or [N,3,4] (or one 4x4 / 3x4) -> [N,4,4] float64."""
    arr = np.asarray(poses, dtype=np.float64)
    if arr.ndim == 2:
        arr = arr[None]
    if arr.ndim != 3 or arr.shape[1:] not in ((4, 4), (3, 4)):
        raise BadInputError(f"{name} have shape {np.shape(poses)}, expected [N,4,4] or [N,3,4]")
    if not np.all(np.isfinite(arr)):
        raise BadInputError(f"{name} contain non-finite values")
    out = np.tile(np.eye(4), (arr.shape[0], 1, 1))
    out[:, :3, :] = arr[:, :3, :]
    return out


def _data_lines(path: PathLike, what: str) -> list[tuple[int, list[str]]]:
    rows = []
    for lineno, line in enumerate(read_text(path, what).splitlines(), start=1):
        line = line.strip()
        if line and not line.startswith("#"):
            rows.append((lineno, line.split()))
    if not rows:
        raise BadInputError(f"{path}: no poses in {what} file")
    return rows


def format_kitti_pose_line(pose: np.ndarray) -> str:
    """The 12 numbers of a 4x4 or 3x4 pose as one KITTI line (no newline)."""
    p = _as_poses(pose, "pose")[0]
    return " ".join(_SPEC % v for v in p[:3].ravel())


def read_kitti_poses(path: PathLike) -> np.ndarray:
    """KITTI poses file -> [N,4,4] float64 camera-to-world poses."""
    rows = _data_lines(path, "KITTI poses")
    out = np.tile(np.eye(4), (len(rows), 1, 1))
    for i, (lineno, tokens) in enumerate(rows):
        if len(tokens) != 12:
            raise BadInputError(f"{path}: line {lineno}: {len(tokens)} numbers, expected 12 (KITTI pose)")
        out[i, :3, :] = floats(tokens, path, f"line {lineno}").reshape(3, 4)
    return out


def write_kitti_poses(path: PathLike, poses: np.ndarray) -> None:
    """Write [N,4,4] or [N,3,4] poses as a KITTI poses file, atomically."""
    arr = _as_poses(poses)
    atomic_write_text(path, "".join(format_kitti_pose_line(p) + "\n" for p in arr))


def rotation_to_quaternion(R: np.ndarray) -> np.ndarray:
    """[..., 3, 3] rotation matrices -> [..., 4] unit quaternions (qx, qy, qz, qw), qw >= 0 (Shepperd)."""
    R = np.asarray(R, dtype=np.float64)
    if R.shape[-2:] != (3, 3):
        raise BadInputError(f"rotation has shape {R.shape}, expected [..., 3, 3]")
    m = R.reshape(-1, 3, 3)
    tr = m[:, 0, 0] + m[:, 1, 1] + m[:, 2, 2]
    choice = np.argmax(np.stack([tr, m[:, 0, 0], m[:, 1, 1], m[:, 2, 2]], axis=1), axis=1)
    q = np.empty((m.shape[0], 4))
    # Shepperd: divide by the largest of 4w^2, 4x^2, 4y^2, 4z^2 for numerical stability.
    for c in range(4):
        sel = choice == c
        if not np.any(sel):
            continue
        a = m[sel]
        if c == 0:
            s = 2.0 * np.sqrt(np.maximum(1.0 + tr[sel], 1e-300))
            q[sel] = np.stack([(a[:, 2, 1] - a[:, 1, 2]) / s, (a[:, 0, 2] - a[:, 2, 0]) / s,
                               (a[:, 1, 0] - a[:, 0, 1]) / s, 0.25 * s], axis=1)
        else:
            i, j, k = c - 1, c % 3, (c + 1) % 3
            s = 2.0 * np.sqrt(np.maximum(1.0 + a[:, i, i] - a[:, j, j] - a[:, k, k], 1e-300))
            v = np.empty((a.shape[0], 4))
            v[:, i] = 0.25 * s
            v[:, j] = (a[:, j, i] + a[:, i, j]) / s
            v[:, k] = (a[:, k, i] + a[:, i, k]) / s
            v[:, 3] = (a[:, k, j] - a[:, j, k]) / s
            q[sel] = v
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    q[q[:, 3] < 0] *= -1.0
    return q.reshape(R.shape[:-2] + (4,))


def quaternion_to_rotation(q: np.ndarray) -> np.ndarray:
    """[..., 4] quaternions (qx, qy, qz, qw), normalised here -> [..., 3, 3] rotation matrices."""
    q = np.asarray(q, dtype=np.float64)
    if q.shape[-1] != 4:
        raise BadInputError(f"quaternion has shape {q.shape}, expected [..., 4]")
    n = np.linalg.norm(q, axis=-1, keepdims=True)
    if np.any(n < 1e-12) or not np.all(np.isfinite(n)):
        raise BadInputError("quaternion has zero or non-finite norm")
    x, y, z, w = np.moveaxis(q / n, -1, 0)
    R = np.stack([
        1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w),
        2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w),
        2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y),
    ], axis=-1)
    return R.reshape(q.shape[:-1] + (3, 3))


def read_tum(path: PathLike) -> tuple[np.ndarray, np.ndarray]:
    """TUM trajectory -> (timestamps [N] seconds, poses [N,4,4] float64); '#' lines are comments."""
    rows = _data_lines(path, "TUM trajectory")
    data = np.empty((len(rows), 8))
    for i, (lineno, tokens) in enumerate(rows):
        if len(tokens) != 8:
            raise BadInputError(f"{path}: line {lineno}: {len(tokens)} numbers, expected 8 "
                                "(timestamp tx ty tz qx qy qz qw)")
        data[i] = floats(tokens, path, f"line {lineno}")
    if np.any(np.linalg.norm(data[:, 4:], axis=1) < 1e-12):
        raise BadInputError(f"{path}: a quaternion has zero norm")
    poses = np.tile(np.eye(4), (len(rows), 1, 1))
    poses[:, :3, :3] = quaternion_to_rotation(data[:, 4:])
    poses[:, :3, 3] = data[:, 1:4]
    return data[:, 0].copy(), poses


def format_tum_line(timestamp: float | str, pose: np.ndarray) -> str:
    """``timestamp tx ty tz qx qy qz qw`` of one camera-to-world pose [4, 4] or [3, 4] (no newline);
    ``timestamp`` in seconds (9 decimals), or a text written as it is (``stamp_text``)."""
    arr = np.asarray(pose, dtype=np.float64)
    q = rotation_to_quaternion(arr[:3, :3])
    nums = " ".join(_SPEC % v for v in (*arr[:3, 3], *q))
    return f"{timestamp if isinstance(timestamp, str) else f'{float(timestamp):.9f}'} {nums}"


def stamp_text(stamp_ns: int) -> str:
    """An exact stamp in nanoseconds as seconds with 9 decimals (``1767225600.123456789``): a float
    of seconds since 1970 holds only about 7 of them."""
    sec, nsec = divmod(int(stamp_ns), 1_000_000_000)
    return f"{sec}.{nsec:09d}"


def write_tum(path: PathLike, timestamps: np.ndarray, poses: np.ndarray) -> None:
    """Write a TUM trajectory (``timestamp tx ty tz qx qy qz qw`` a line), atomically."""
    arr = _as_poses(poses)
    t = np.asarray(timestamps, dtype=np.float64).ravel()
    if t.shape[0] != arr.shape[0]:
        raise BadInputError(f"{t.shape[0]} timestamps for {arr.shape[0]} poses")
    atomic_write_text(path, "".join(format_tum_line(ti, p) + "\n" for ti, p in zip(t, arr)))
