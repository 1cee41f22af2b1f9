"""Photometric appearance loss: SSIM + Charbonnier-penalised absolute difference (paper eq. 5).

Per pixel and channel:
    alpha * rho(clip((1 - SSIM) / 2, 0, 1)) + (1 - alpha) * rho(|pred - target|)
then the mean over channels and the (masked) mean over pixels. The SSIM term follows the
monodepth convention (1 - SSIM) / 2 clipped to [0, 1] inside rho; the paper writes
alpha / 2 * rho(1 - SSIM). With rho ~ |x|^0.9 the two differ by a factor 2^0.1 ~ 1.07 on the
SSIM term only. The floor (identical images) is rho(0) = eps^(2 charb_alpha), not 0.
"""

from __future__ import annotations

from collections.abc import Sequence

import torch
from torch import Tensor

from undemon.errors import BadInputError
from undemon.losses.charbonnier import charbonnier
from undemon.losses.ssim import ssim

__all__ = ["appearance_map", "appearance_loss", "appearance_losses", "masked_mean", "Pair"]


def appearance_map(pred: Tensor, target: Tensor, alpha: float = 0.85, charb_alpha: float = 0.45,
                   eps: float = 1e-3) -> Tensor:
    """Per-pixel appearance error [B, 1, H, W] (mean over channels) of images [B, C, H, W]."""
    if pred.shape != target.shape or pred.dim() != 4:
        raise BadInputError(f"appearance_loss: pred and target must be [B, C, H, W] of one shape, "
                            f"got {tuple(pred.shape)} and {tuple(target.shape)}")
    dssim = torch.clamp((1.0 - ssim(pred, target)) / 2.0, 0.0, 1.0)
    per_channel = (alpha * charbonnier(dssim, charb_alpha, eps)
                   + (1.0 - alpha) * charbonnier((pred - target).abs(), charb_alpha, eps))
    return per_channel.mean(dim=1, keepdim=True)


def masked_mean(values: Tensor, mask: Tensor | None) -> Tensor:
    """Mean of values [B, 1, H, W]; with a mask [B, 1, H, W] (weights >= 0), sum(v m) / sum(m).

    An all-zero mask gives 0 (no pixel contributes), not NaN.
    """
    if mask is None:
        return values.mean()
    if mask.shape != values.shape:
        raise BadInputError(f"appearance_loss: mask must be {tuple(values.shape)}, "
                            f"got {tuple(mask.shape)}")
    mask = mask.to(values.dtype)
    return (values * mask).sum() / mask.sum().clamp_min(1e-7)


def appearance_loss(pred: Tensor, target: Tensor, alpha: float = 0.85, mask: Tensor | None = None,
                    charb_alpha: float = 0.45, eps: float = 1e-3) -> Tensor:
    """Scalar appearance loss of a reconstruction ``pred`` against ``target`` [B, C, H, W].

    ``mask`` [B, 1, H, W] (e.g. the inverse warp's validity) restricts the mean to its pixels.
    """
    return masked_mean(appearance_map(pred, target, alpha, charb_alpha, eps), mask)


Pair = tuple[Tensor, Tensor, "Tensor | None"]  # (reconstruction, target, mask or None), each [B, C|1, H, W]


def appearance_losses(pairs: Sequence[Pair], alpha: float = 0.85, charb_alpha: float = 0.45,
                      eps: float = 1e-3) -> list[Tensor]:
    """``appearance_loss`` of each (pred, target, mask) pair, computed in one batched pass.

    All pairs must share one shape [B, C, H, W]; the SSIM and Charbonnier maps of every pair come
    from a single ``appearance_map`` over the pairs stacked on the batch axis (the same values
    as one call per pair, with a fraction of the kernel launches). Returns one scalar per pair.
    """
    if not pairs:
        return []
    shape = pairs[0][0].shape
    for pred, target, _ in pairs:
        if pred.shape != shape or target.shape != shape:
            raise BadInputError(f"appearance_losses: every pair must be {tuple(shape)}, got "
                                f"{tuple(pred.shape)} and {tuple(target.shape)}")
    if len(pairs) == 1:
        pred, target, mask = pairs[0]
        return [appearance_loss(pred, target, alpha, mask, charb_alpha, eps)]
    maps = appearance_map(torch.cat([p for p, _, _ in pairs]), torch.cat([t for _, t, _ in pairs]),
                          alpha, charb_alpha, eps).split(shape[0])
    return [masked_mean(m, mask) for m, (_, _, mask) in zip(maps, pairs)]
