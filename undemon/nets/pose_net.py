"""The UnDEMoN pose network (paper section 3.4; docs/DESIGN.md section 5).

Input: the snippet's n frames stacked on channels, target first ([B, 3n, H, W], RGB in [0, 1]).
Seven stride-2 convs (16, 32, 64, 128, 256, 256, 512 channels), flatten, FC 512 + ReLU, then
two separate FC heads for translation and rotation. Output: translation head x
``translation_scale``, rotation head x ``rotation_scale`` (the paper: both 0.1), shape [B, n-1, 6] =
(tx, ty, tz in metres, rx, ry, rz in radians) of T_{target->source} for each source frame in
time order; R = Rz @ Ry @ Rx. The FC layer fixes the input size and n per model.
"""

from __future__ import annotations

import torch
from torch import nn

from undemon.nets.layers import conv_relu, init_relu_convs, scaled_channels

__all__ = ["PoseNet", "SUPPORTED_SNIPPETS", "TRANSLATION_SCALE", "OUTPUT_SCALE"]

CONV_CHANNELS = (16, 32, 64, 128, 256, 256, 512)
CONV_KERNELS = (7, 5, 3, 3, 3, 3, 3)
FC_FEATURES = 512
OUTPUT_SCALE = 0.1  # the paper's factor on both heads (the rotation head keeps it)
TRANSLATION_SCALE = 1.0
"""The factor on the translation head that undemon trains with by default (the paper: 0.1, which
leaves the steps near zero for thousands of Adam steps; benchmarks/training.md). Checkpoints
written before the option existed were trained with ``OUTPUT_SCALE``."""
SUPPORTED_SNIPPETS = (2, 3, 5)


class PoseNet(nn.Module):
    """Snippet [B, 3n, H, W] -> relative poses [B, n-1, 6].

    Args:
        snippet: frames per snippet n (2, 3 or 5).
        height, width: the fixed input size (multiples of 128).
        width_mult: channel multiplier for the convs and the FC layer (1.0 = paper size).
        min_channels: floor on every layer's width when narrowing.
        translation_scale, rotation_scale: factors on the two heads' outputs (paper: 0.1 each;
            undemon's default translation factor is ``TRANSLATION_SCALE``).
            With Adam the weights move about ``lr`` a step whatever the gradient's size, so the
            factor sets how fast the output can move: metres a step for translation.
    """

    def __init__(self, snippet: int = 3, height: int = 256, width: int = 512, width_mult: float = 1.0,
                 min_channels: int = 8, translation_scale: float = TRANSLATION_SCALE,
                 rotation_scale: float = OUTPUT_SCALE) -> None:
        super().__init__()
        if snippet not in SUPPORTED_SNIPPETS:
            raise ValueError(f"snippet must be one of {SUPPORTED_SNIPPETS}, got {snippet}")
        if height % 128 or width % 128:
            raise ValueError(f"PoseNet height and width must be multiples of 128, got {height}x{width}")
        self.snippet, self.height, self.width = int(snippet), int(height), int(width)
        self.width_mult = float(width_mult)
        chans = [scaled_channels(c, width_mult, min_channels) for c in CONV_CHANNELS]
        layers = []
        in_ch = 3 * snippet
        for ch, k in zip(chans, CONV_KERNELS):
            layers.append(conv_relu(in_ch, ch, k, stride=2))
            in_ch = ch
        self.encoder = nn.Sequential(*layers)
        stride = 2 ** len(CONV_CHANNELS)
        flat = in_ch * (height // stride) * (width // stride)
        fc = scaled_channels(FC_FEATURES, width_mult, min_channels)
        self.fc = nn.Sequential(nn.Flatten(), nn.Linear(flat, fc), nn.ReLU(inplace=True))
        self.translation = nn.Linear(fc, 3 * (snippet - 1))
        self.rotation = nn.Linear(fc, 3 * (snippet - 1))
        init_relu_convs(self)
        self.translation_scale, self.rotation_scale = float(translation_scale), float(rotation_scale)

    def forward(self, snippet: torch.Tensor) -> torch.Tensor:
        b, c, h, w = snippet.shape
        if c != 3 * self.snippet or h != self.height or w != self.width:
            raise ValueError(f"PoseNet expects [B, {3 * self.snippet}, {self.height}, {self.width}], "
                             f"got {list(snippet.shape)}")
        features = self.fc(self.encoder(snippet))
        n_src = self.snippet - 1
        t = self.translation(features).view(b, n_src, 3)
        r = self.rotation(features).view(b, n_src, 3)
        return torch.cat([self.translation_scale * t, self.rotation_scale * r], dim=2)
