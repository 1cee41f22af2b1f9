"""Temporal loss: the target frame rebuilt from each source frame by depth + pose inverse warping."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Literal

from torch import Tensor

from undemon.errors import BadInputError
from undemon.geometry.warp import inverse_warp
from undemon.losses.appearance import Pair, appearance_losses

__all__ = ["temporal_loss", "temporal_pairs", "reduce_sources"]


def temporal_pairs(target: Tensor, sources: Sequence[Tensor], depth_t: Tensor, T_t_to_s: Tensor,
                   K: Tensor) -> list[Pair]:
    """[(source j inverse-warped into the target, target, valid_j)] for each source j in order.

    Shapes as ``temporal_loss``; valid_j [B, 1, H, W] marks the pixels that project inside source j.
    """
    n_src = len(sources)
    if n_src == 0 or T_t_to_s.dim() != 4 or T_t_to_s.shape[1] != n_src \
            or T_t_to_s.shape[-2:] != (4, 4):
        raise BadInputError(f"temporal_loss: T_t_to_s must be [B, {n_src}, 4, 4] for {n_src} "
                            f"sources (at least one), got {tuple(T_t_to_s.shape)}")
    pairs = []
    for j, src in enumerate(sources):
        warped, valid = inverse_warp(src, depth_t, T_t_to_s[:, j], K)
        pairs.append((warped, target, valid))
    return pairs


def reduce_sources(losses: Sequence[Tensor], reduction: Literal["sum", "mean"]) -> Tensor:
    """The temporal term from one loss per source: their sum (paper) or mean."""
    if reduction not in ("sum", "mean"):
        raise BadInputError(f"temporal_loss: reduction must be 'sum' or 'mean', got {reduction!r}")
    total = sum(losses[1:], losses[0])
    return total / len(losses) if reduction == "mean" else total


def temporal_loss(target: Tensor, sources: Sequence[Tensor], depth_t: Tensor, T_t_to_s: Tensor,
                  K: Tensor, alpha: float = 0.85, charb_alpha: float = 0.45, eps: float = 1e-3,
                  reduction: Literal["sum", "mean"] = "sum") -> Tensor:
    """Scalar: appearance of ``target`` vs inverse_warp(source_j), masked by validity, over j.

    target: [B, 3, H, W]; sources: n-1 tensors [B, 3, H, W] in time order; depth_t: [B, 1, H, W]
    metres; T_t_to_s: [B, n-1, 4, 4] (entry j maps target-camera points into source j);
    K: [B, 3, 3] pixels at this resolution. ``reduction`` "sum" (paper: sum over the n-1
    sources) or "mean" (independent of n). Pixels projecting outside a source are left out of
    that source's mean.
    """
    if reduction not in ("sum", "mean"):
        raise BadInputError(f"temporal_loss: reduction must be 'sum' or 'mean', got {reduction!r}")
    pairs = temporal_pairs(target, sources, depth_t, T_t_to_s, K)
    return reduce_sources(appearance_losses(pairs, alpha, charb_alpha, eps), reduction)
