"""Training losses (PyTorch, paper section 3.5; docs/DESIGN.md section 6).

Charbonnier penalty, 3x3 SSIM, appearance (SSIM + L1-Charbonnier), stereo spatial and
left-right consistency losses, temporal (depth + pose) loss, edge-aware Sobel smoothness, and
the multi-scale objective ``UndemonLoss`` configured by ``LossWeights``.
"""

from undemon.losses.appearance import appearance_loss, appearance_map, masked_mean
from undemon.losses.charbonnier import charbonnier
from undemon.losses.mirror_consistency import mirror_consistency_loss
from undemon.losses.smoothness import smoothness_loss, sobel
from undemon.losses.spatial import lr_consistency_loss, spatial_loss
from undemon.losses.ssim import ssim
from undemon.losses.temporal import temporal_loss
from undemon.losses.undemon_loss import PART_KEYS, LossWeights, UndemonLoss

__all__ = [
    "charbonnier", "ssim", "appearance_map", "appearance_loss", "masked_mean",
    "sobel", "smoothness_loss", "spatial_loss", "lr_consistency_loss", "temporal_loss",
    "LossWeights", "UndemonLoss", "PART_KEYS", "mirror_consistency_loss",
]
