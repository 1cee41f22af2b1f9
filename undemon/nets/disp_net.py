"""The UnDEMoN disparity network (paper section 3.4; docs/DESIGN.md section 5).

DispNet-style encoder-decoder, ReLU, no normalisation (optionally GroupNorm in the decoder).
Encoder: 7 conv pairs (first conv stride 2) with 32..512 channels; decoder: 7 upsampling stages
with skips from the encoder and, at the 3 finest stages, the upsampled coarser disparity. Output: 4 scales, each
[B, 2, H/2^s, W/2^s] (channel 0 = left disparity, 1 = right), as a fraction of image width in
[1e-5, 0.3]. H and W must be multiples of 128.
"""

from __future__ import annotations

import math

import torch
from torch import nn
from torch.nn import functional as F

from undemon.nets.layers import NORMS, UpConv, conv_relu, init_relu_convs, scaled_channels

__all__ = ["DispNet", "DISP_MAX", "DISP_MIN", "DECODER_NORMS"]

DECODER_NORMS = NORMS

ENCODER_CHANNELS = (32, 64, 128, 256, 512, 512, 512)
ENCODER_KERNELS = (7, 5, 3, 3, 3, 3, 3)
DECODER_CHANNELS = (512, 512, 256, 128, 64, 32, 16)
DISP_MAX = 0.3
DISP_MIN = 1e-5
NUM_SCALES = 4
INITIAL_DISP = 0.01  # fraction of width at initialisation: in the plausible range (2.5 px at 256 wide)


class _DispHead(nn.Module):
    """3x3 conv to 2 channels, then max(DISP_MAX * sigmoid, DISP_MIN) (exactly within [DISP_MIN, DISP_MAX])."""

    def __init__(self, in_ch: int) -> None:
        super().__init__()
        self.conv = nn.Conv2d(in_ch, 2, 3, padding=1)

    def reset(self) -> None:
        """Small weights and a bias that starts every pixel near INITIAL_DISP.

        Starting at sigmoid(0) = 0.15 of the width (38 px at 256 wide) puts the photometric
        loss far from any match, and the finest scale then barely learns.
        """
        p = INITIAL_DISP / DISP_MAX
        nn.init.normal_(self.conv.weight, std=1e-3)
        nn.init.constant_(self.conv.bias, math.log(p / (1.0 - p)))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return (DISP_MAX * torch.sigmoid(self.conv(x))).clamp_min(DISP_MIN)


class DispNet(nn.Module):
    """Image [B, 3, H, W] (RGB in [0, 1]) -> list of 4 disparities, finest first.

    Args:
        width_mult: channel multiplier (1.0 = the paper's 31.6M-parameter network).
        min_channels: floor on every stage's channel count when narrowing.
        num_outputs: scales returned (4 for training; 1 = finest only, for export).
        decoder_norm: "none" (the paper) or "group": GroupNorm after every decoder conv (the
            up-convs and the i-convs; not the disparity heads).
    """

    def __init__(self, width_mult: float = 1.0, min_channels: int = 16, num_outputs: int = NUM_SCALES,
                 decoder_norm: str = "none") -> None:
        super().__init__()
        if decoder_norm not in DECODER_NORMS:
            raise ValueError(f"decoder_norm must be one of {', '.join(DECODER_NORMS)}, got {decoder_norm!r}")
        self.decoder_norm = decoder_norm
        if not 1 <= num_outputs <= NUM_SCALES:
            raise ValueError(f"num_outputs must be 1..{NUM_SCALES}, got {num_outputs}")
        self.width_mult = float(width_mult)
        self.min_channels = int(min_channels)
        self.num_outputs = int(num_outputs)
        enc = [scaled_channels(c, width_mult, min_channels) for c in ENCODER_CHANNELS]
        dec = [scaled_channels(c, width_mult, min_channels) for c in DECODER_CHANNELS]

        # the channels of the parts each conv reads, in forward's concatenation order, keyed by the
        # conv's parameter prefix (undemon.train.widen maps a trained network's channels with it)
        self.input_parts: dict[str, tuple[int, ...]] = {}
        self.encoder = nn.ModuleList()
        in_ch = 3
        for j, (ch, k) in enumerate(zip(enc, ENCODER_KERNELS)):
            self.encoder.append(nn.Sequential(conv_relu(in_ch, ch, k, stride=2), conv_relu(ch, ch, k)))
            self.input_parts[f"encoder.{j}.0.0"], self.input_parts[f"encoder.{j}.1.0"] = (in_ch,), (ch,)
            in_ch = ch

        # Decoder stage i upsamples to encoder level 5 - i (level -1 = input resolution).
        self.upconvs = nn.ModuleList()
        self.iconvs = nn.ModuleList()
        self.disp_heads = nn.ModuleDict()
        for i, ch in enumerate(dec):
            skip_level = len(enc) - 2 - i
            skip_ch = enc[skip_level] if skip_level >= 0 else 0
            disp_ch = 2 if i >= 4 else 0  # stages 4, 5, 6 get the upsampled coarser disparity
            parts = tuple(c for c in (ch, skip_ch, disp_ch) if c)
            self.upconvs.append(UpConv(in_ch, ch, norm=decoder_norm))
            self.iconvs.append(conv_relu(sum(parts), ch, 3, norm=decoder_norm))
            self.input_parts[f"upconvs.{i}.conv.0"], self.input_parts[f"iconvs.{i}.0"] = (in_ch,), parts
            if i >= 3:
                self.disp_heads[str(i)] = _DispHead(ch)
                self.input_parts[f"disp_heads.{i}.conv"] = (ch,)
            in_ch = ch
        init_relu_convs(self)
        for head in self.disp_heads.values():
            head.reset()

    def forward(self, image: torch.Tensor) -> list[torch.Tensor]:
        h, w = image.shape[-2:]
        if h % 128 or w % 128:
            raise ValueError(f"DispNet input height and width must be multiples of 128, got {h}x{w}")
        skips = []
        x = image
        for block in self.encoder:
            x = block(x)
            skips.append(x)
        disps: list[torch.Tensor] = []
        disp = None
        for i, (upconv, iconv) in enumerate(zip(self.upconvs, self.iconvs)):
            x = upconv(x)
            parts = [x]
            skip_level = len(skips) - 2 - i
            if skip_level >= 0:
                parts.append(skips[skip_level])
            if disp is not None:
                parts.append(F.interpolate(disp, scale_factor=2.0, mode="bilinear", align_corners=False))
            x = iconv(torch.cat(parts, dim=1))
            if str(i) in self.disp_heads:  # scale index 6 - i (0 = full resolution)
                disp = self.disp_heads[str(i)](x)
                if 6 - i < self.num_outputs:
                    disps.append(disp)
        return disps[::-1]
