"""Pinhole intrinsics for resized images and for the network's output pyramid.

Convention (KITTI / monodepth, as ``undemon.camera.Camera.scaled``): resizing an image by
(sx, sy) scales fx and cx by sx, fy and cy by sy.
"""

from __future__ import annotations

from torch import Tensor

from undemon.errors import BadInputError

__all__ = ["scale_intrinsics", "intrinsics_pyramid"]


def _check_k(K: Tensor, where: str) -> None:
    if K.dim() < 2 or tuple(K.shape[-2:]) != (3, 3):
        raise BadInputError(f"{where}: K must be [..., 3, 3], got {tuple(K.shape)}")


def scale_intrinsics(K: Tensor, sx: float, sy: float) -> Tensor:
    """K [..., 3, 3] (pixels) for the image resized by ``sx`` horizontally, ``sy`` vertically.

    Rows 0 (fx, skew, cx) are multiplied by sx and row 1 (fy, cy) by sy; row 2 is kept.
    Returns a new tensor; differentiable w.r.t. K.
    """
    _check_k(K, "scale_intrinsics")
    scale = K.new_tensor([[sx], [sy], [1.0]])
    return K * scale


def intrinsics_pyramid(K: Tensor, num_scales: int = 4) -> list[Tensor]:
    """[K_0, ..., K_{num_scales-1}] with level s scaled by 1 / 2**s (level 0 is K itself)."""
    _check_k(K, "intrinsics_pyramid")
    if num_scales < 1:
        raise BadInputError(f"intrinsics_pyramid: num_scales must be >= 1, got {num_scales}")
    return [scale_intrinsics(K, 0.5**s, 0.5**s) for s in range(num_scales)]
