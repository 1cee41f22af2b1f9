"""Raise the far field's share of the DispNet's gradient, leaving the forward pass as it is.

The head's disparity is DISP_MAX * sigmoid(z); its slope dd/dz = d * (1 - d / DISP_MAX) shrinks with
the disparity, so a far pixel (2-3 px at 256 wide) sends the network 7-9x less gradient than a pixel
at 20 px for the same error in the loss. This rescales each pixel's gradient as if the head's slope
there were its slope at REFERENCE_DISP, at most `max_gain` times; the values are untouched, so a
model trained with it exports and runs exactly as any other.
"""

from __future__ import annotations

import torch

from undemon.nets.disp_net import DISP_MAX

__all__ = ["REFERENCE_DISP", "far_gradient_gain", "raise_far_gradient"]

REFERENCE_DISP = 0.08  # fraction of width (20 px at 256 wide); pixels at or above it keep their gradient


def _head_slope(disp: torch.Tensor) -> torch.Tensor:
    """d(disp)/dz of the sigmoid head at `disp` (fraction of width), any shape."""
    return disp * (1.0 - disp / DISP_MAX)


def far_gradient_gain(disp: torch.Tensor, max_gain: float) -> torch.Tensor:
    """Per-pixel factor in [1, max_gain]: the head's slope at REFERENCE_DISP over its slope at `disp`."""
    reference = _head_slope(torch.tensor(REFERENCE_DISP, dtype=disp.dtype, device=disp.device))
    return (reference / _head_slope(disp).clamp_min(1e-12)).clamp(1.0, max_gain)


def raise_far_gradient(disp: torch.Tensor, max_gain: float) -> torch.Tensor:
    """`disp` [B, 2, H, W] (fraction of width) with the same values and its gradient times the gain.

    max_gain = 1 returns `disp` itself (the paper's head).
    """
    if max_gain == 1.0:
        return disp
    gain = far_gradient_gain(disp.detach(), max_gain)
    return disp.detach() + (disp - disp.detach()) * gain
