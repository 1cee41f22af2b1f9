"""Differentiable image warps: stereo (horizontal) and temporal (depth + pose) inverse warping.

Pixel convention: pixel (row i, column j) has its centre at image coordinates (x=j, y=i), so the
centres span [0, W-1] x [0, H-1] and K maps camera rays to these coordinates. Sampling uses
``grid_sample(align_corners=True)`` with the matching normalisation x_n = 2 x / (W - 1) - 1, so
a sample at an integer coordinate returns that pixel exactly (a constant k-pixel shift is exact at
every pixel centre that stays inside the image). Bilinear interpolation; outside the image the
border pixel is repeated (border clamp). Images must be at least 2x2.
"""

from __future__ import annotations

import torch
import torch.nn.functional as F
from torch import Tensor

from undemon.errors import BadInputError

__all__ = ["horizontal_warp", "reconstruct_left", "reconstruct_right", "inverse_warp"]

_MIN_Z = 1e-3  # metres: points closer to (or behind) the source camera are invalid
_EDGE_TOL = 1e-3  # pixels: rounding slack on the [0, W-1] x [0, H-1] validity span


def _check_image(img: Tensor, name: str, where: str) -> None:
    if img.dim() != 4 or img.shape[-1] < 2 or img.shape[-2] < 2:
        raise BadInputError(f"{where}: {name} must be [B, C, H, W] with H, W >= 2, "
                            f"got {tuple(img.shape)}")


def _check_map(m: Tensor, img: Tensor, name: str, where: str) -> None:
    b, _, h, w = img.shape
    if tuple(m.shape) != (b, 1, h, w):
        raise BadInputError(f"{where}: {name} must be [{b}, 1, {h}, {w}], got {tuple(m.shape)}")


def _sample(img: Tensor, x: Tensor, y: Tensor) -> Tensor:
    """Bilinear samples of img [B, C, H, W] at pixel coordinates x, y [B, H', W'] (border clamp)."""
    h, w = img.shape[-2:]
    grid = torch.stack([2.0 * x / (w - 1) - 1.0, 2.0 * y / (h - 1) - 1.0], dim=-1)
    return F.grid_sample(img, grid.to(img.dtype), mode="bilinear", padding_mode="border",
                         align_corners=True)


def _pixel_grid(b: int, h: int, w: int, like: Tensor) -> tuple[Tensor, Tensor]:
    """Pixel-centre coordinates x, y, each [B, H, W]."""
    ys = torch.arange(h, device=like.device, dtype=like.dtype)
    xs = torch.arange(w, device=like.device, dtype=like.dtype)
    y, x = torch.meshgrid(ys, xs, indexing="ij")
    return x.expand(b, h, w), y.expand(b, h, w)


def horizontal_warp(img: Tensor, offset: Tensor) -> Tensor:
    """img [B, C, H, W] sampled at (x + offset * W, y); offset [B, 1, H, W] is a fraction of width.

    Bilinear, border clamp, pixel centres at integer coordinates (see the module docstring).
    Differentiable w.r.t. img and offset.
    """
    _check_image(img, "img", "horizontal_warp")
    _check_map(offset, img, "offset", "horizontal_warp")
    b, _, h, w = img.shape
    x, y = _pixel_grid(b, h, w, offset)
    return _sample(img, x + offset[:, 0] * w, y)


def reconstruct_left(right: Tensor, disp_left: Tensor) -> Tensor:
    """Left view [B, C, H, W] rebuilt from the right image sampled at x - d_l W (d_l: fraction of width)."""
    return horizontal_warp(right, -disp_left)


def reconstruct_right(left: Tensor, disp_right: Tensor) -> Tensor:
    """Right view [B, C, H, W] rebuilt from the left image sampled at x + d_r W (d_r: fraction of width)."""
    return horizontal_warp(left, disp_right)


def inverse_warp(src: Tensor, depth_t: Tensor, T_t_to_s: Tensor, K: Tensor) -> tuple[Tensor, Tensor]:
    """Target view rebuilt from a source image: p_s = K T_{t->s} D_t K^-1 p_t.

    src: [B, C, H, W] source image; depth_t: [B, 1, H, W] target depth (metres, z along the
    optical axis); T_t_to_s: [B, 4, 4] maps target-camera points into the source camera;
    K: [B, 3, 3] pixels at this resolution (same camera for both views).
    Returns (warped [B, C, H, W], valid [B, 1, H, W] float 0/1): valid where the point lies in
    front of the source camera (z > 1 mm) and projects inside the pixel-centre span
    [0, W-1] x [0, H-1] (+-1e-3 px for rounding), where bilinear sampling needs no border
    clamp. Differentiable w.r.t. src, depth_t, T_t_to_s (and K); valid carries no
    gradient.
    """
    _check_image(src, "src", "inverse_warp")
    _check_map(depth_t, src, "depth_t", "inverse_warp")
    b, _, h, w = src.shape
    if tuple(T_t_to_s.shape) != (b, 4, 4):
        raise BadInputError(f"inverse_warp: T_t_to_s must be [{b}, 4, 4], got {tuple(T_t_to_s.shape)}")
    if tuple(K.shape) != (b, 3, 3):
        raise BadInputError(f"inverse_warp: K must be [{b}, 3, 3], got {tuple(K.shape)}")
    dtype = depth_t.dtype
    K = K.to(dtype)
    T = T_t_to_s.to(dtype)
    x, y = _pixel_grid(b, h, w, depth_t)
    pix = torch.stack([x, y, torch.ones_like(x)], dim=1).reshape(b, 3, h * w)  # [B, 3, N]
    rays = torch.linalg.solve(K, pix)                                           # K^-1 p_t
    points_t = rays * depth_t.reshape(b, 1, h * w)                               # metres
    points_s = T[:, :3, :3] @ points_t + T[:, :3, 3:]
    proj = K @ points_s
    z = proj[:, 2]
    in_front = z > _MIN_Z
    z_safe = torch.where(in_front, z, torch.full_like(z, _MIN_Z))
    xs = (proj[:, 0] / z_safe).reshape(b, h, w)
    ys = (proj[:, 1] / z_safe).reshape(b, h, w)
    lo, hx, hy = -_EDGE_TOL, w - 1 + _EDGE_TOL, h - 1 + _EDGE_TOL
    valid = in_front.reshape(b, h, w) & (xs >= lo) & (xs <= hx) & (ys >= lo) & (ys <= hy)
    warped = _sample(src, xs, ys)
    return warped, valid.unsqueeze(1).to(src.dtype)
