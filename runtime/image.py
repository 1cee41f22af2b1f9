"""Image reading and preprocessing to the networks' input convention (numpy + OpenCV).

Arrays in this package are RGB (H, W, 3), gray (H, W) or (H, W, 1), or RGBA (H, W, 4), of dtype
uint8 (0..255), uint16 (0..65535) or float (0..1). The networks take float32 RGB in [0, 1],
NCHW. Resizing is ``undemon.preprocess.resize``, the one the training loader uses (area
interpolation when either side shrinks, bilinear otherwise), and runs in the input's dtype
before the conversion to float (fast, and memory stays small for huge images; uint8 results
round to whole levels).
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Literal

import cv2
import numpy as np

from undemon.errors import BadInputError
from undemon.formats.image_check import MAX_IMAGE_PIXELS, check_pixel_count, image_size_from_header
from undemon.formats.sequence import IMAGE_SUFFIXES
from undemon.preprocess import resize, to_unit_float

__all__ = ["IMAGE_SUFFIXES", "MAX_IMAGE_PIXELS", "read_image", "to_rgb", "to_rgb8", "resize", "to_unit_float",
           "to_network_input", "ChannelOrder"]

ChannelOrder = Literal["rgb", "bgr"]


def read_image(path: str | os.PathLike[str]) -> np.ndarray:
    """Read an image file as RGB (H, W, 3) or gray (H, W), uint8 or uint16, EXIF orientation applied.

    Alpha is dropped. Raises BadInputError naming the file when it is missing, empty, not a
    decodable image, a truncated or corrupt PNG / JPEG (checked before decoding, so that libpng
    prints nothing) or larger than ``MAX_IMAGE_PIXELS`` (``undemon.formats.image_check``).
    """
    p = Path(path)
    if not p.is_file():
        raise BadInputError(f"{p}: image not found" if not p.exists() else f"{p}: not an image file (a folder?)")
    try:
        data = p.read_bytes()
    except OSError as exc:
        raise BadInputError(f"{p}: cannot read image: {exc.strerror or exc}") from None
    if not data:
        raise BadInputError(f"{p}: image file is empty (0 bytes)")
    image_size_from_header(data, p)  # truncated / corrupt PNG and JPEG, oversized images: before decoding
    image = cv2.imdecode(np.frombuffer(data, np.uint8), cv2.IMREAD_ANYCOLOR | cv2.IMREAD_ANYDEPTH)
    if image is None or image.size == 0:
        raise BadInputError(f"{p}: not a readable image (unknown format, truncated or corrupt)")
    check_pixel_count(image.shape[1], image.shape[0], p)
    if image.ndim == 3 and image.shape[2] == 4:
        image = cv2.cvtColor(image, cv2.COLOR_BGRA2RGB)
    elif image.ndim == 3 and image.shape[2] == 3:
        image = cv2.cvtColor(image, cv2.COLOR_BGR2RGB)
    return image


def to_rgb(image: np.ndarray, order: ChannelOrder = "rgb") -> np.ndarray:
    """Three-channel RGB view of ``image`` (gray replicated, alpha dropped, BGR swapped); dtype kept.

    Raises BadInputError for empty arrays, unsupported shapes or dtypes.
    """
    image = np.asarray(image)
    if image.size == 0 or image.ndim not in (2, 3):
        raise BadInputError(f"image must be (H, W), (H, W, 1), (H, W, 3) or (H, W, 4), got shape {image.shape}")
    if image.dtype == np.bool_ or not (np.issubdtype(image.dtype, np.floating) or image.dtype in (np.uint8, np.uint16)):
        raise BadInputError(f"image dtype must be uint8, uint16 or float, got {image.dtype}")
    if np.issubdtype(image.dtype, np.floating) and image.dtype != np.float32:
        image = image.astype(np.float32)
    if image.ndim == 2:
        image = image[:, :, None]
    channels = image.shape[2]
    if channels == 1:
        return np.repeat(image, 3, axis=2)
    if channels not in (3, 4):
        raise BadInputError(f"image must have 1, 3 or 4 channels, got {channels}")
    rgb = image[:, :, :3]
    return np.ascontiguousarray(rgb[:, :, ::-1] if order == "bgr" else rgb)


def to_network_input(image: np.ndarray, height: int, width: int, order: ChannelOrder = "rgb") -> np.ndarray:
    """Network input [1, 3, height, width] float32 RGB in [0, 1] from any supported image."""
    rgb = resize(to_rgb(image, order), width, height)
    return np.ascontiguousarray(to_unit_float(rgb).transpose(2, 0, 1)[None])


def to_rgb8(image: np.ndarray, order: ChannelOrder = "rgb") -> np.ndarray:
    """RGB uint8 (H, W, 3) for display and point-cloud colours (16-bit and float rescaled)."""
    rgb = to_rgb(image, order)
    if rgb.dtype == np.uint8:
        return rgb
    return np.clip(np.rint(to_unit_float(rgb) * 255.0), 0, 255).astype(np.uint8)
