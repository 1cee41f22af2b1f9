"""6-DoF pose vectors <-> rigid transforms.

A pose vector is (tx, ty, tz, rx, ry, rz): translation in metres, Euler angles in radians, with
R = Rz(rz) @ Ry(ry) @ Rx(rx) (rotate about x first, then y, then z, in the fixed frame). The 4x4
transform is T = [[R, t], [0, 1]], mapping p -> R p + t (as T_{t->s}: camera t coordinates into
camera s coordinates).
"""

from __future__ import annotations

import torch
from torch import Tensor

from undemon.errors import BadInputError

__all__ = ["euler_to_matrix", "matrix_to_euler", "pose_vec_to_mat", "mat_to_pose_vec"]


def euler_to_matrix(angles: Tensor) -> Tensor:
    """Rotation matrices [..., 3, 3] from Euler angles [..., 3] = (rx, ry, rz) radians; R = Rz Ry Rx."""
    if angles.shape[-1:] != (3,):
        raise BadInputError(f"euler_to_matrix: angles must be [..., 3], got {tuple(angles.shape)}")
    rx, ry, rz = angles.unbind(-1)
    cx, sx = torch.cos(rx), torch.sin(rx)
    cy, sy = torch.cos(ry), torch.sin(ry)
    cz, sz = torch.cos(rz), torch.sin(rz)
    # Rz @ Ry @ Rx multiplied out.
    rows = [
        cz * cy, cz * sy * sx - sz * cx, cz * sy * cx + sz * sx,
        sz * cy, sz * sy * sx + cz * cx, sz * sy * cx - cz * sx,
        -sy, cy * sx, cy * cx,
    ]
    return torch.stack(rows, dim=-1).reshape(*angles.shape[:-1], 3, 3)


def matrix_to_euler(R: Tensor) -> Tensor:
    """Euler angles [..., 3] = (rx, ry, rz) of rotations R [..., 3, 3] = Rz Ry Rx.

    Exact inverse of ``euler_to_matrix`` for |ry| < pi/2 (rx, rz in (-pi, pi]); at |ry| = pi/2
    (gimbal lock) one of many valid answers.
    """
    if R.dim() < 2 or tuple(R.shape[-2:]) != (3, 3):
        raise BadInputError(f"matrix_to_euler: R must be [..., 3, 3], got {tuple(R.shape)}")
    rx = torch.atan2(R[..., 2, 1], R[..., 2, 2])
    ry = torch.atan2(-R[..., 2, 0], torch.sqrt(R[..., 2, 1] ** 2 + R[..., 2, 2] ** 2))
    rz = torch.atan2(R[..., 1, 0], R[..., 0, 0])
    return torch.stack([rx, ry, rz], dim=-1)


def pose_vec_to_mat(vec: Tensor) -> Tensor:
    """4x4 transforms [..., 4, 4] from pose vectors [..., 6] = (tx, ty, tz, rx, ry, rz)."""
    if vec.shape[-1:] != (6,):
        raise BadInputError(f"pose_vec_to_mat: vec must be [..., 6], got {tuple(vec.shape)}")
    R = euler_to_matrix(vec[..., 3:])
    t = vec[..., :3].unsqueeze(-1)
    top = torch.cat([R, t], dim=-1)  # [..., 3, 4]
    bottom = torch.zeros_like(top[..., :1, :])
    bottom[..., 0, 3] = 1.0
    return torch.cat([top, bottom], dim=-2)


def mat_to_pose_vec(T: Tensor) -> Tensor:
    """Pose vectors [..., 6] = (tx, ty, tz, rx, ry, rz) of transforms [..., 4, 4] (or [..., 3, 4])."""
    if T.dim() < 2 or tuple(T.shape[-2:]) not in ((4, 4), (3, 4)):
        raise BadInputError(f"mat_to_pose_vec: T must be [..., 4, 4], got {tuple(T.shape)}")
    return torch.cat([T[..., :3, 3], matrix_to_euler(T[..., :3, :3])], dim=-1)
