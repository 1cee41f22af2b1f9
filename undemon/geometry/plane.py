"""Exact views of a textured plane Z_world = plane_z: ground truth for checking warps and losses.

Written independently of ``warp`` (explicit ray-plane intersection, no K^-1 or grid_sample), so
a test comparing the two checks the warp's conventions rather than repeating them.
"""

from __future__ import annotations

from collections.abc import Callable

import torch
from torch import Tensor

from undemon.errors import BadInputError

__all__ = ["render_plane"]

Texture = Callable[[Tensor, Tensor], Tensor]


def render_plane(texture: Texture, K: Tensor, cam_to_world: Tensor, height: int, width: int,
                 plane_z: float) -> tuple[Tensor, Tensor]:
    """Render the plane Z_world = plane_z (metres) as seen by B pinhole cameras.

    texture(X, Y): colour of the plane point (X, Y, plane_z), X, Y [B, H, W] metres ->
    [B, C, H, W]. K: [B, 3, 3] pixels (no skew), pixel centres at integer coordinates.
    cam_to_world: [B, 4, 4] camera pose in the world (x right, y down, z forward).
    Returns (image [B, C, H, W] sampled exactly at pixel centres, depth [B, 1, H, W] = camera z
    of the plane point, metres). Raises BadInputError if the plane is behind some pixel's ray.
    """
    b = K.shape[0]
    if tuple(K.shape) != (b, 3, 3) or tuple(cam_to_world.shape) != (b, 4, 4):
        raise BadInputError(f"render_plane: K must be [B, 3, 3] and cam_to_world [B, 4, 4], "
                            f"got {tuple(K.shape)} and {tuple(cam_to_world.shape)}")
    dtype, device = K.dtype, K.device
    ys, xs = torch.meshgrid(torch.arange(height, dtype=dtype, device=device),
                            torch.arange(width, dtype=dtype, device=device), indexing="ij")
    fx, fy = K[:, 0, 0, None, None], K[:, 1, 1, None, None]
    cx, cy = K[:, 0, 2, None, None], K[:, 1, 2, None, None]
    ray_c = torch.stack([(xs - cx) / fx, (ys - cy) / fy, torch.ones_like(xs - cx)], dim=-1)  # z = 1
    R = cam_to_world[:, None, None, :3, :3].to(dtype)
    origin = cam_to_world[:, None, None, :3, 3].to(dtype)
    ray_w = (R @ ray_c.unsqueeze(-1)).squeeze(-1)  # [B, H, W, 3]
    s = (plane_z - origin[..., 2]) / ray_w[..., 2]  # ray parameter = camera z (ray_c z = 1)
    if not bool(torch.all(torch.isfinite(s) & (s > 0))):
        raise BadInputError("render_plane: the plane is not in front of every pixel of the camera")
    point = origin + s.unsqueeze(-1) * ray_w
    return texture(point[..., 0], point[..., 1]), s.unsqueeze(1)
