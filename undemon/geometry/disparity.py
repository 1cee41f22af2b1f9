"""Disparity (fraction of image width) <-> metric depth (metres).

Z = f_x * b / (d * W): f_x in pixels at width W (the width the disparity refers to), baseline b
in metres, d a fraction of W. Since f_x / W is resolution independent, any (f_x, W) taken at the
same resolution gives the same depth.

This is the differentiable torch form used inside training (the networks' disparity is > 0,
so there are no invalid pixels). Everything else converts with the numpy implementation
``undemon.disparity``, which also fixes the invalid-pixel convention (NaN).
"""

from __future__ import annotations

from torch import Tensor

from undemon.errors import BadInputError

__all__ = ["disparity_to_depth", "depth_to_disparity"]


def _per_batch(value: float | Tensor, like: Tensor, name: str, where: str) -> float | Tensor:
    """A float as is; a 0-d or [B] tensor reshaped to [B, 1, ..., 1] to broadcast against ``like``."""
    if not isinstance(value, Tensor):
        return float(value)
    if value.dim() == 0:
        return value.to(like.dtype)
    if value.dim() != 1 or value.shape[0] != like.shape[0]:
        raise BadInputError(f"{where}: {name} must be a float or a [B={like.shape[0]}] tensor, "
                            f"got shape {tuple(value.shape)}")
    return value.to(like.dtype).view(-1, *([1] * (like.dim() - 1)))


def disparity_to_depth(disp: Tensor, fx: float | Tensor, baseline: float | Tensor,
                       width: int | float) -> Tensor:
    """Metric depth [B, 1, H, W] (metres) from disparity [B, 1, H, W] (fraction of width, > 0).

    ``fx``: pixels at image width ``width``; ``baseline``: metres; each a float or a [B] tensor.
    No clamping: the caller keeps d > 0 (the networks' output is >= 1e-5).
    """
    fx_ = _per_batch(fx, disp, "fx", "disparity_to_depth")
    b_ = _per_batch(baseline, disp, "baseline", "disparity_to_depth")
    return fx_ * b_ / (disp * float(width))


def depth_to_disparity(depth: Tensor, fx: float | Tensor, baseline: float | Tensor,
                       width: int | float) -> Tensor:
    """Disparity (fraction of width) from metric depth (metres, > 0); inverse of disparity_to_depth."""
    fx_ = _per_batch(fx, depth, "fx", "depth_to_disparity")
    b_ = _per_batch(baseline, depth, "baseline", "depth_to_disparity")
    return fx_ * b_ / (depth * float(width))
