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

import os

import numpy as np

from undemon.errors import BadInputError
from undemon.formats.image import NO_FAST_PNG_ENV, decode_image, fast_png_decoder, read_image
from undemon.formats.image_check import MAX_IMAGE_PIXELS
from undemon.formats.sequence import IMAGE_SUFFIXES
from undemon.model_format import NETWORK_STRIDE
from undemon.preprocess import ChannelOrder, resize, to_chw_unit, to_rgb, to_rgb8, to_unit_float

__all__ = ["IMAGE_SUFFIXES", "MAX_IMAGE_PIXELS", "read_image", "decode_image", "fast_png_decoder", "NO_FAST_PNG_ENV",
           "to_rgb", "to_rgb8", "resize", "to_unit_float", "to_network_input", "smallest_image", "ChannelOrder"]


def smallest_image(height: int, width: int) -> tuple[int, int]:
    """(width, height) in pixels of the smallest image a network of input ``height`` x ``width``
    takes: its coarsest feature map (``NETWORK_STRIDE`` times smaller), so that each of that map's
    cells sees at least one pixel of the image."""
    return max(1, width // NETWORK_STRIDE), max(1, height // NETWORK_STRIDE)


def to_network_input(image: np.ndarray, height: int, width: int, order: ChannelOrder = "rgb", *,
                     channels_last: bool = False, name: str | os.PathLike[str] = "image") -> np.ndarray:
    """Network input float32 RGB in [0, 1] from any supported image: [1, 3, height, width], or
    [1, height, width, 3] with ``channels_last``. Every image reaches the networks through here.

    Raises:
        BadInputError: naming ``name``, for an image smaller than ``smallest_image`` (a smaller one
            carries less than one pixel per cell of the network's coarsest feature map: the depth
            and motion would be the network's guess, not a measurement).
    """
    rgb = to_rgb(image, order)  # refuses arrays that are no image
    h, w = rgb.shape[:2]
    min_w, min_h = smallest_image(height, width)
    if w < min_w or h < min_h:
        raise BadInputError(f"{name}: image is {w}x{h} pixels, smaller than the network's coarsest feature map "
                            f"({min_w}x{min_h} cells at its {width}x{height} input, 1/{NETWORK_STRIDE}): it needs at "
                            f"least {min_w}x{min_h} pixels to measure anything")
    if channels_last:
        return to_unit_float(resize(rgb, width, height))[None]
    return to_chw_unit(rgb, height, width)[None]
