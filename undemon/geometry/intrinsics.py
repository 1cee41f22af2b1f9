"""Pinhole intrinsics for resized images and for the network's output pyramid.

Convention (``undemon.camera``: pixel centres at integer coordinates, as ``cv2.resize`` and
``F.interpolate(align_corners=False)`` map pixels): resizing an image by (sx, sy) scales fx by
sx and fy by sy and maps the principal point as a pixel coordinate, cx' = (cx + 0.5) * sx - 0.5.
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

    K' = A @ K with A the pixel map x' = sx * x + (sx - 1) / 2, y' = sy * y + (sy - 1) / 2: fx and
    skew times sx, fy times sy, cx' = (cx + 0.5) * sx - 0.5 (``undemon.camera.resized_coordinate``).
    Returns a new tensor; differentiable w.r.t. K.
    """
    _check_k(K, "scale_intrinsics")
    A = K.new_tensor([[sx, 0.0, 0.5 * sx - 0.5], [0.0, sy, 0.5 * sy - 0.5], [0.0, 0.0, 1.0]])
    return A @ K


def intrinsics_pyramid(K: Tensor, num_scales: int = 4) -> list[Tensor]:
    """[K_0, ..., K_{num_scales-1}] with level s scaled by 1 / 2**s (level 0 is K itself)."""
    _check_k(K, "intrinsics_pyramid")
    if num_scales < 1:
        raise BadInputError(f"intrinsics_pyramid: num_scales must be >= 1, got {num_scales}")
    return [scale_intrinsics(K, 0.5**s, 0.5**s) for s in range(num_scales)]
