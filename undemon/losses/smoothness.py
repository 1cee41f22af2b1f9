"""Edge-aware disparity smoothness with Sobel gradients (paper eq. 7)."""

from __future__ import annotations

import torch
import torch.nn.functional as F
from torch import Tensor

from undemon.errors import BadInputError
from undemon.losses.charbonnier import charbonnier

__all__ = ["sobel", "smoothness_loss"]

def sobel(x: Tensor) -> tuple[Tensor, Tensor]:
    """Per-channel (d/dx, d/dy) of x [B, C, H, W], per pixel, replicate padding (same size).

    The Sobel kernels divided by 8 (a unit ramp has gradient exactly 1), applied separably as a
    central difference then a [1, 2, 1] / 4 smoothing across it; differencing first makes a
    constant map's gradient exactly 0 everywhere, borders included.
    """
    p = F.pad(x, (1, 1, 1, 1), mode="replicate")
    dx = (p[..., :, 2:] - p[..., :, :-2]) / 2.0           # [B, C, H+2, W]
    dy = (p[..., 2:, :] - p[..., :-2, :]) / 2.0           # [B, C, H, W+2]
    gx = (dx[..., :-2, :] + 2.0 * dx[..., 1:-1, :] + dx[..., 2:, :]) / 4.0
    gy = (dy[..., :, :-2] + 2.0 * dy[..., :, 1:-1] + dy[..., :, 2:]) / 4.0
    return gx, gy


def smoothness_loss(disp: Tensor, img: Tensor, use_charbonnier: bool = False,
                    charb_alpha: float = 0.45, eps: float = 1e-3) -> Tensor:
    """Scalar mean(|dx d| e^{-|dx I|}) + mean(|dy d| e^{-|dy I|}).

    disp: [B, 1, H, W] (fraction of width); img: [B, 3, H, W] in [0, 1] at the same size;
    |dI| is the channel mean of |Sobel(img)|. ``use_charbonnier`` replaces |.| by rho (the
    paper's form). Floor (constant disparity): 0, or 2 eps^(2 charb_alpha) with Charbonnier.
    """
    if disp.dim() != 4 or disp.shape[1] != 1 or img.dim() != 4 or img.shape[-2:] != disp.shape[-2:] \
            or img.shape[0] != disp.shape[0]:
        raise BadInputError(f"smoothness_loss: disp must be [B, 1, H, W] and img [B, C, H, W] of the "
                            f"same B, H, W, got {tuple(disp.shape)} and {tuple(img.shape)}")
    dx, dy = sobel(disp)
    ix, iy = sobel(img)
    sx = dx * torch.exp(-ix.abs().mean(dim=1, keepdim=True))
    sy = dy * torch.exp(-iy.abs().mean(dim=1, keepdim=True))
    if use_charbonnier:
        return charbonnier(sx, charb_alpha, eps).mean() + charbonnier(sy, charb_alpha, eps).mean()
    return sx.abs().mean() + sy.abs().mean()
