"""Building blocks shared by the networks: same-padded conv + ReLU, nearest upsample + conv."""

from __future__ import annotations

import math

import torch
from torch import nn

__all__ = ["conv_relu", "UpConv", "scaled_channels", "init_relu_convs", "NORMS", "NORM_GROUPS"]

NORMS = ("none", "group")
"""Normalisations a conv + ReLU block may have between the two: none (the paper) or GroupNorm."""
NORM_GROUPS = 8  # GroupNorm groups (fewer when the channels do not divide): no batch statistics,
#                  so training and inference compute the same thing and the ONNX export keeps it


def scaled_channels(channels: int, width_mult: float, min_channels: int) -> int:
    """``channels * width_mult`` rounded, floored at ``min_channels`` (narrow ReLU stages can die)."""
    return max(int(min_channels), int(round(channels * width_mult)))


def conv_relu(in_ch: int, out_ch: int, kernel: int, stride: int = 1, norm: str = "none") -> nn.Sequential:
    """Conv2d with zero 'same' padding (kernel // 2) followed by ReLU; stride 2 halves H and W.

    ``norm="group"`` puts a GroupNorm (``NORM_GROUPS`` groups) between the conv and the ReLU.
    """
    if norm not in NORMS:
        raise ValueError(f"norm must be one of {', '.join(NORMS)}, got {norm!r}")
    conv = nn.Conv2d(in_ch, out_ch, kernel, stride, padding=kernel // 2)
    if norm == "group":
        return nn.Sequential(conv, nn.GroupNorm(math.gcd(out_ch, NORM_GROUPS), out_ch), nn.ReLU(inplace=True))
    return nn.Sequential(conv, nn.ReLU(inplace=True))


class UpConv(nn.Module):
    """x2 nearest upsampling then a 3x3 conv + ReLU: [B, C_in, H, W] -> [B, C_out, 2H, 2W].

    Same parameter count as the authors' 3x3 transposed conv; nearest + conv quantises better
    and fuses well in onnxruntime.
    """

    def __init__(self, in_ch: int, out_ch: int, norm: str = "none") -> None:
        super().__init__()
        self.conv = conv_relu(in_ch, out_ch, 3, norm=norm)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.conv(nn.functional.interpolate(x, scale_factor=2.0, mode="nearest"))


def init_relu_convs(module: nn.Module) -> None:
    """He (Kaiming) normal init for every conv, zero biases.

    PyTorch's default init shrinks the signal by about 2x per ReLU layer; over DispNet's ~30
    layers the outputs become near-constant and the finest disparity does not learn.
    """
    for m in module.modules():
        if isinstance(m, nn.Conv2d):
            nn.init.kaiming_normal_(m.weight, mode="fan_in", nonlinearity="relu")
            if m.bias is not None:
                nn.init.zeros_(m.bias)
