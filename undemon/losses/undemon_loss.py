"""The UnDEMoN training objective over the disparity pyramid (paper eq. 4, docs/DESIGN.md section 6).

Per scale s (disparity [B, 2, H_s, W_s]; channel 0 left, 1 right):
    spatial_w * (L_ap(left) + L_ap(right))                               stereo reconstruction
  + temporal_w * sum_j L_ap(left_t, left_j warped by depth_l, T_{t->j})   if poses are given
  + smoothness_w / 2^s * (L_ds(d_l, left_t) + L_ds(d_r, right_t))
  + lr_w * L_lr(d_l, d_r)                                                if use_lr_consistency
summed over the scales. Images are resized to (H_s, W_s) with area interpolation and K scaled by
(W_s / W, H_s / H); depth_l = disparity_to_depth(d_l, fx_s, baseline, W_s). The temporal term
uses the left stream; ``temporal_right`` adds the right stream with the rig-conjugated pose
E T E^-1, E = translation (-b, 0, 0) (the right camera sits b metres along the left's x axis,
same orientation and K: a rectified rig).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Literal

import torch
import torch.nn.functional as F
from torch import Tensor

from undemon.errors import BadInputError
from undemon.geometry.disparity import disparity_to_depth
from undemon.geometry.intrinsics import scale_intrinsics
from undemon.geometry.pose import pose_vec_to_mat
from undemon.losses.appearance import appearance_losses
from undemon.losses.smoothness import smoothness_loss
from undemon.losses.spatial import lr_consistency_loss, stereo_pairs
from undemon.losses.temporal import reduce_sources, temporal_pairs
from undemon.snippet import target_first_order, target_index

__all__ = ["LossWeights", "UndemonLoss", "PART_KEYS"]

PART_KEYS = ("spatial", "temporal", "smooth", "left_right", "total")  # left_right: LR consistency


@dataclass(frozen=True)
class LossWeights:
    """Weights and penalty parameters of the objective (defaults: the paper's).

    ``smoothness`` is the weight at scale 0; scale s uses smoothness / 2**s.
    ``temporal_reduction``: "sum" over the n-1 source frames (paper) or "mean".
    ``full_resolution``: the reconstruction and left-right terms of every scale are computed at
    the input size on the bilinearly upsampled disparity (monodepth2), not on images resized to
    the scale (the paper); the smoothness term stays at each scale.
    """

    spatial: float = 1.0
    temporal: float = 1.0
    smoothness: float = 0.1
    lr_consistency: float = 1.0
    use_lr_consistency: bool = True
    charbonnier_alpha: float = 0.45
    charbonnier_eps: float = 1e-3
    ssim_alpha: float = 0.85
    num_scales: int = 4
    temporal_reduction: Literal["sum", "mean"] = "sum"
    temporal_right: bool = False
    smooth_charbonnier: bool = False
    full_resolution: bool = False  # reconstruct every scale at the input size (upsampled disparities)

    def __post_init__(self) -> None:
        for name in ("spatial", "temporal", "smoothness", "lr_consistency", "charbonnier_eps"):
            if not getattr(self, name) >= 0:
                raise BadInputError(f"LossWeights: {name} must be >= 0, got {getattr(self, name)}")
        if not 0.0 < self.charbonnier_alpha <= 1.0:
            raise BadInputError(f"LossWeights: charbonnier_alpha must be in (0, 1], "
                                f"got {self.charbonnier_alpha}")
        if not 0.0 <= self.ssim_alpha <= 1.0:
            raise BadInputError(f"LossWeights: ssim_alpha must be in [0, 1], got {self.ssim_alpha}")
        if int(self.num_scales) != self.num_scales or self.num_scales < 1:
            raise BadInputError(f"LossWeights: num_scales must be an integer >= 1, got {self.num_scales}")
        if self.temporal_reduction not in ("sum", "mean"):
            raise BadInputError(f"LossWeights: temporal_reduction must be 'sum' or 'mean', "
                                f"got {self.temporal_reduction!r}")


def _resize(frames: Tensor, size: tuple[int, int]) -> Tensor:
    """frames [B, m, 3, H, W] -> [B, m, 3, *size] by area interpolation (identity at the same size)."""
    if tuple(frames.shape[-2:]) == size:
        return frames
    return F.interpolate(frames.flatten(0, 1), size=size, mode="area").unflatten(0, frames.shape[:2])


def _rig_conjugate(T: Tensor, baseline: Tensor) -> Tensor:
    """Right-camera T_{t->s} [B, m, 4, 4] from the left camera's: E T E^-1, E = translate(-b)."""
    E = torch.eye(4, dtype=T.dtype, device=T.device).repeat(T.shape[0], 1, 1)
    E[:, 0, 3] = -baseline.to(T.dtype)
    E_inv = E.clone()
    E_inv[:, 0, 3] = baseline.to(T.dtype)
    return E[:, None] @ T @ E_inv[:, None]


class UndemonLoss:
    """Callable objective: ``loss(disp_pyramid, batch, poses) -> (total, parts)``."""

    def __init__(self, weights: LossWeights | None = None, compile: bool = False) -> None:
        """``compile``: run each scale's terms through ``torch.compile`` (inductor fuses the SSIM,
        Charbonnier and warp arithmetic and its backward; one compilation per scale size, then
        the same values as eager within float rounding). Needs a C++ compiler on a CPU."""
        self.weights = weights if weights is not None else LossWeights()
        self._terms = torch.compile(self._scale_terms, dynamic=False) if compile else self._scale_terms

    def __call__(self, disp_pyramid: Sequence[Tensor], batch: Mapping[str, Tensor],
                 poses: Tensor | None) -> tuple[Tensor, dict[str, Tensor]]:
        """Total loss (scalar, differentiable) and its weighted parts (detached scalars).

        disp_pyramid: the first ``num_scales`` levels are used, level s [B, 2, H_s, W_s]
        (fraction of width; channel 0 left, 1 right), finest first. batch: ``left``, ``right``
        [B, n, 3, H, W] in time order (target c = (n-1)//2), ``K`` [B, 3, 3] at H x W,
        ``baseline`` [B] metres. poses: [B, n-1, 6] T_{target->source} vectors in time order,
        or None (stereo only: the temporal part is 0). parts keys: PART_KEYS; total = sum of
        the other four, each summed over the scales.
        """
        left, right, K, baseline = self._check(disp_pyramid, batch, poses)
        n = left.shape[1]
        c = target_index(n)
        # target first, then the sources in time order; only the target without poses
        frames = target_first_order(n) if poses is not None else [c]
        T_left = T_right = None
        if poses is not None:
            T_left = pose_vec_to_mat(poses)
            if self.weights.temporal_right:
                T_right = _rig_conjugate(T_left, baseline)
        left, right = left[:, frames], right[:, frames if T_right is not None else [c]]
        sums = dict.fromkeys(PART_KEYS[:-1], left.new_zeros(()))
        for s, disp in enumerate(disp_pyramid[: self.weights.num_scales]):
            for key, value in self._terms(s, disp, left, right, K, baseline, T_left,
                                                T_right).items():
                sums[key] = sums[key] + value
        total = sums["spatial"] + sums["temporal"] + sums["smooth"] + sums["left_right"]
        parts = {k: v.detach() for k, v in sums.items()}
        parts["total"] = total.detach()
        return total, parts

    def _scale_terms(self, s: int, disp: Tensor, left: Tensor, right: Tensor, K: Tensor,
                     baseline: Tensor, T_left: Tensor | None,
                     T_right: Tensor | None) -> dict[str, Tensor]:
        """Weighted terms at scale s. left/right: [B, m, 3, H, W], target first (see __call__)."""
        w = self.weights
        ap = dict(alpha=w.ssim_alpha, charb_alpha=w.charbonnier_alpha, eps=w.charbonnier_eps)
        size = (int(disp.shape[-2]), int(disp.shape[-1]))
        left_s, right_s = _resize(left, size), _resize(right, size)
        smooth_inputs = ((disp[:, 0:1], left_s[:, 0]), (disp[:, 1:2], right_s[:, 0]))
        if w.full_resolution and size != tuple(left.shape[-2:]):
            size = (int(left.shape[-2]), int(left.shape[-1]))
            disp = F.interpolate(disp, size=size, mode="bilinear", align_corners=False)  # fraction of width
            left_s, right_s = left, right
        d_l, d_r = disp[:, 0:1], disp[:, 1:2]
        terms = {}
        pairs = stereo_pairs(left_s[:, 0], right_s[:, 0], d_l, d_r)
        streams = []
        if T_left is not None:
            K_s = scale_intrinsics(K, size[1] / left.shape[-1], size[0] / left.shape[-2])
            for d, frames, T in ((d_l, left_s, T_left), (d_r, right_s, T_right)):
                if T is None:
                    continue
                depth = disparity_to_depth(d, K_s[:, 0, 0], baseline, size[1])
                new = temporal_pairs(frames[:, 0], list(frames[:, 1:].unbind(1)), depth, T, K_s)
                streams.append((len(pairs), len(new)))
                pairs += new
        losses = appearance_losses(pairs, **ap)  # every reconstruction of this scale in one pass
        terms["spatial"] = w.spatial * (losses[0] + losses[1])
        smooth = sum(smoothness_loss(d, img, w.smooth_charbonnier, w.charbonnier_alpha,
                                     w.charbonnier_eps)
                     for d, img in smooth_inputs)
        terms["smooth"] = w.smoothness / 2**s * smooth
        if w.use_lr_consistency:
            terms["left_right"] = w.lr_consistency * lr_consistency_loss(d_l, d_r, w.charbonnier_alpha,
                                                                         w.charbonnier_eps)
        if streams:
            terms["temporal"] = w.temporal * sum(reduce_sources(losses[a:a + k], w.temporal_reduction)
                                                 for a, k in streams)
        return terms

    def _check(self, disp_pyramid: Sequence[Tensor], batch: Mapping[str, Tensor],
               poses: Tensor | None) -> tuple[Tensor, Tensor, Tensor, Tensor]:
        """Validate shapes; returns (left, right, K, baseline [B] tensor)."""
        for key in ("left", "right", "K", "baseline"):
            if key not in batch:
                raise BadInputError(f"UndemonLoss: batch has no {key!r} entry")
        left, right, K = batch["left"], batch["right"], batch["K"]
        if left.dim() != 5 or left.shape[2] != 3 or right.shape != left.shape:
            raise BadInputError(f"UndemonLoss: batch 'left' and 'right' must be [B, n, 3, H, W] of "
                                f"one shape, got {tuple(left.shape)} and {tuple(right.shape)}")
        b, n, _, h, width = left.shape
        if tuple(K.shape) != (b, 3, 3):
            raise BadInputError(f"UndemonLoss: batch 'K' must be [{b}, 3, 3], got {tuple(K.shape)}")
        baseline = torch.as_tensor(batch["baseline"], dtype=left.dtype, device=left.device)
        if baseline.dim() == 0:
            baseline = baseline.expand(b)
        if tuple(baseline.shape) != (b,):
            raise BadInputError(f"UndemonLoss: batch 'baseline' must be [{b}], "
                                f"got {tuple(baseline.shape)}")
        if len(disp_pyramid) < self.weights.num_scales:
            raise BadInputError(f"UndemonLoss: {len(disp_pyramid)} disparity scales given, "
                                f"num_scales is {self.weights.num_scales}")
        for s, disp in enumerate(disp_pyramid[: self.weights.num_scales]):
            if disp.dim() != 4 or disp.shape[:2] != (b, 2) or disp.shape[-2] > h \
                    or disp.shape[-1] > width or min(disp.shape[-2:]) < 2:
                raise BadInputError(f"UndemonLoss: disparity scale {s} must be [{b}, 2, H_s, W_s] "
                                    f"with 2 <= H_s <= {h}, 2 <= W_s <= {width}, "
                                    f"got {tuple(disp.shape)}")
        if poses is not None:
            if n < 2 or tuple(poses.shape) != (b, n - 1, 6):
                raise BadInputError(f"UndemonLoss: poses must be [{b}, {n - 1}, 6] for {n}-frame "
                                    f"snippets (n >= 2), got {tuple(poses.shape)}")
        return left, right, K, baseline
