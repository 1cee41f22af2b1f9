"""Stereo (spatial) losses: appearance of each view rebuilt from the other, and left-right
disparity consistency. Warp directions as ``undemon.geometry.reconstruct_left/right``."""

from __future__ import annotations

from torch import Tensor

from undemon.errors import BadInputError
from undemon.geometry.warp import reconstruct_left, reconstruct_right
from undemon.losses.appearance import Pair, appearance_losses
from undemon.losses.charbonnier import charbonnier

__all__ = ["spatial_loss", "stereo_pairs", "lr_consistency_loss"]


def _check_disp(disp_l: Tensor, disp_r: Tensor, where: str) -> None:
    if disp_l.dim() != 4 or disp_l.shape[1] != 1 or disp_l.shape != disp_r.shape:
        raise BadInputError(f"{where}: disp_l and disp_r must be [B, 1, H, W] of one shape, "
                            f"got {tuple(disp_l.shape)} and {tuple(disp_r.shape)}")


def stereo_pairs(left: Tensor, right: Tensor, disp_l: Tensor, disp_r: Tensor) -> list[Pair]:
    """[(left rebuilt from the right at x - d_l W, left, None), (right rebuilt at x + d_r W, right, None)].

    left, right: [B, 3, H, W]; disp_l, disp_r: [B, 1, H, W] fraction of width.
    """
    _check_disp(disp_l, disp_r, "spatial_loss")
    return [(reconstruct_left(right, disp_l), left, None), (reconstruct_right(left, disp_r), right, None)]


def spatial_loss(left: Tensor, right: Tensor, disp_l: Tensor, disp_r: Tensor, alpha: float = 0.85,
                 charb_alpha: float = 0.45, eps: float = 1e-3) -> tuple[Tensor, dict[str, Tensor]]:
    """L_ap(left, right at x - d_l W) + L_ap(right, left at x + d_r W).

    left, right: [B, 3, H, W]; disp_l, disp_r: [B, 1, H, W] fraction of width.
    Returns (scalar sum, {"left": scalar, "right": scalar}).
    """
    loss_l, loss_r = appearance_losses(stereo_pairs(left, right, disp_l, disp_r), alpha, charb_alpha, eps)
    return loss_l + loss_r, {"left": loss_l, "right": loss_r}


def lr_consistency_loss(disp_l: Tensor, disp_r: Tensor, charb_alpha: float = 0.45,
                        eps: float = 1e-3) -> Tensor:
    """mean rho(|d_l - d_r(x - d_l W)|) + mean rho(|d_r - d_l(x + d_r W)|); floor 2 eps^(2 a)."""
    _check_disp(disp_l, disp_r, "lr_consistency_loss")
    left_term = charbonnier((disp_l - reconstruct_left(disp_r, disp_l)).abs(), charb_alpha, eps)
    right_term = charbonnier((disp_r - reconstruct_right(disp_l, disp_r)).abs(), charb_alpha, eps)
    return left_term.mean() + right_term.mean()
