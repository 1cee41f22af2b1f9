"""Structural similarity over 3x3 windows (monodepth convention)."""

from __future__ import annotations

import torch.nn.functional as F
from torch import Tensor

from undemon.errors import BadInputError

__all__ = ["ssim", "SSIM_C1", "SSIM_C2"]

SSIM_C1 = 0.01**2
SSIM_C2 = 0.03**2


def ssim(x: Tensor, y: Tensor) -> Tensor:
    """SSIM map [B, C, H, W] of images x, y [B, C, H, W] in [0, 1] (1 = identical).

    Local means, variances and covariance are 3x3 box averages (``avg_pool2d``) over the images
    reflection-padded by one pixel, so the map has the input size; C1 = 0.01^2, C2 = 0.03^2.
    Values lie in [-1, 1]; not clipped.
    """
    if x.shape != y.shape or x.dim() != 4:
        raise BadInputError(f"ssim: x and y must be [B, C, H, W] of one shape, got "
                            f"{tuple(x.shape)} and {tuple(y.shape)}")
    x = F.pad(x, (1, 1, 1, 1), mode="reflect")
    y = F.pad(y, (1, 1, 1, 1), mode="reflect")
    mu_x = F.avg_pool2d(x, 3, 1)
    mu_y = F.avg_pool2d(y, 3, 1)
    sigma_x = F.avg_pool2d(x * x, 3, 1) - mu_x * mu_x
    sigma_y = F.avg_pool2d(y * y, 3, 1) - mu_y * mu_y
    sigma_xy = F.avg_pool2d(x * y, 3, 1) - mu_x * mu_y
    num = (2 * mu_x * mu_y + SSIM_C1) * (2 * sigma_xy + SSIM_C2)
    den = (mu_x * mu_x + mu_y * mu_y + SSIM_C1) * (sigma_x + sigma_y + SSIM_C2)
    return num / den
