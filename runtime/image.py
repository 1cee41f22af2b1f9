"""Image reading and preprocessing to the networks' input convention (numpy + OpenCV).

Reading is ``undemon.formats.image`` (the training data reads through it too), the array
conventions and resizing ``undemon.preprocess``: arrays are RGB (H, W, 3), gray (H, W) or
(H, W, 1), or RGBA (H, W, 4), of dtype uint8 (0..255), uint16 (0..65535) or float (0..1). The
networks take float32 RGB in [0, 1], NCHW. Resizing is ``undemon.preprocess.resize``, the one
the training loader uses (area interpolation when either side shrinks, bilinear otherwise), and
runs in the input's dtype before the conversion to float (fast, and memory stays small for huge
images; uint8 results round to whole levels).
"""

from __future__ import annotations

import numpy as np

from undemon.formats.image import NO_FAST_PNG_ENV, decode_image, fast_png_decoder, read_image
from undemon.formats.image_check import MAX_IMAGE_PIXELS
from undemon.formats.sequence import IMAGE_SUFFIXES
from undemon.preprocess import ChannelOrder, resize, to_chw_unit, to_rgb, to_rgb8, to_unit_float

__all__ = ["IMAGE_SUFFIXES", "MAX_IMAGE_PIXELS", "read_image", "decode_image", "fast_png_decoder", "NO_FAST_PNG_ENV", "to_rgb",
           "to_rgb8", "resize", "to_unit_float", "to_network_input", "ChannelOrder"]


def to_network_input(image: np.ndarray, height: int, width: int, order: ChannelOrder = "rgb") -> np.ndarray:
    """Network input [1, 3, height, width] float32 RGB in [0, 1] from any supported image."""
    return to_chw_unit(to_rgb(image, order), height, width)[None]
