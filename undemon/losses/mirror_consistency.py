"""Mirror consistency of the pose network: a snippet and its left-right mirror must give mirrored motions.

Mirroring the frames about the principal point (x -> 2 cx - x) shows what a camera with the same
intrinsics would see of the mirrored world, whose motion is the camera's own seen in the mirror
x -> -x: tx, ry and rz change sign, ty, tz and rx stay (R = Rz Ry Rx). The term is the mean absolute
difference between the poses of a snippet and the mirrored poses of its mirror, translations in
metres and rotations in degrees (so that a 0.1 m and a 0.1 degree disagreement weigh alike). It is
what test-time mirror averaging does, trained in.
"""

from __future__ import annotations

import math

import torch
from torch import Tensor

from undemon.errors import BadInputError

__all__ = ["mirror_about_columns", "mirror_poses", "mirror_consistency_loss", "POSE_MIRROR_SIGNS"]

POSE_MIRROR_SIGNS = (-1.0, 1.0, 1.0, 1.0, -1.0, -1.0)  # tx ty tz rx ry rz in the mirror x -> -x
DEGREES_PER_RADIAN = 180.0 / math.pi


def mirror_about_columns(frames: Tensor, cx: Tensor) -> Tensor:
    """Frames [B, C, H, W] mirrored about column cx [B] (pixels, pixel centres at integers): pixel x
    takes the value at 2 cx - x, by linear interpolation; sources outside the image repeat the edge."""
    if frames.dim() != 4 or cx.shape != (frames.shape[0],):
        raise BadInputError(f"mirror_about_columns: frames [B, C, H, W] and cx [B] expected, got "
                            f"{tuple(frames.shape)} and {tuple(cx.shape)}")
    b, c, h, w = frames.shape
    x = torch.arange(w, device=frames.device, dtype=torch.float32)
    source = (2.0 * cx.to(torch.float32)[:, None] - x[None, :]).clamp(0.0, w - 1.0)  # [B, W]
    left = source.floor().clamp(max=w - 2)
    weight = (source - left).to(frames.dtype)                                       # [B, W]
    index = left.long()[:, None, None, :].expand(b, c, h, w)
    lo = frames.gather(3, index)
    hi = frames.gather(3, index + 1)
    return lo + (hi - lo) * weight[:, None, None, :]


def mirror_poses(poses: Tensor) -> Tensor:
    """Poses [..., 6] (tx ty tz rx ry rz; metres, radians) seen in the mirror x -> -x."""
    signs = torch.tensor(POSE_MIRROR_SIGNS, dtype=poses.dtype, device=poses.device)
    return poses * signs


def mirror_consistency_loss(poses: Tensor, poses_of_mirrored: Tensor) -> Tensor:
    """Scalar: |poses - mirror(poses_of_mirrored)| for poses [B, S, 6], as the mean of two means: over
    the translation components (metres) and over the rotation components (degrees), halved so that
    an equal disagreement in every component scores it. Zero when the motions commute with the mirror."""
    if poses.shape != poses_of_mirrored.shape or poses.shape[-1] != 6:
        raise BadInputError(f"mirror_consistency_loss: two [..., 6] pose tensors of one shape expected, got "
                            f"{tuple(poses.shape)} and {tuple(poses_of_mirrored.shape)}")
    diff = (poses - mirror_poses(poses_of_mirrored)).abs()
    return 0.5 * (diff[..., :3].mean() + DEGREES_PER_RADIAN * diff[..., 3:].mean())
