"""One image preprocessing for training and inference (numpy + OpenCV, torch-free).

Arrays are RGB (H, W, 3), gray (H, W) or (H, W, 1), or RGBA (H, W, 4), of dtype uint8 (0..255),
uint16 (0..65535) or float (0..1); ``to_rgb`` gives every one as three-channel RGB. The networks
take float32 RGB in [0, 1], channels first. Both the training loader
(``undemon.data.snippets``) and the runtime (``undemon.runtime.image``) resize through
``resize`` here, so a model sees at inference the same interpolation it was trained on:
area interpolation when either side shrinks (it averages the pixels that fold into one, so a
shrinking axis does not alias), bilinear when both sides grow or stay.
"""

from __future__ import annotations

from typing import Literal

import cv2
import numpy as np

from undemon.errors import BadInputError

__all__ = ["resize", "to_unit_float", "to_chw_unit", "to_rgb", "to_rgb8", "ChannelOrder"]

ChannelOrder = Literal["rgb", "bgr"]


def resize(image: np.ndarray, width: int, height: int) -> np.ndarray:
    """``image`` [h, w(, c)] resized to ``width`` x ``height`` pixels, dtype kept.

    Area interpolation when either side shrinks, bilinear otherwise; the same array back when
    the size already matches.
    """
    h, w = image.shape[:2]
    if (w, h) == (width, height):
        return image
    shrink = width < w or height < h
    return cv2.resize(image, (int(width), int(height)), interpolation=cv2.INTER_AREA if shrink else cv2.INTER_LINEAR)


def to_unit_float(image: np.ndarray) -> np.ndarray:
    """float32 in [0, 1]: uint8 / 255, uint16 / 65535, float clipped; non-finite values refused."""
    if image.dtype == np.uint8:  # one pass: the cast happens inside the multiplication
        return np.multiply(image, np.float32(1.0 / 255.0), dtype=np.float32)
    if image.dtype == np.uint16:
        return np.multiply(image, np.float32(1.0 / 65535.0), dtype=np.float32)
    out = image.astype(np.float32)
    if not np.isfinite(out).all():
        raise BadInputError("image contains NaN or infinite values")
    return np.clip(out, 0.0, 1.0)


def to_chw_unit(rgb: np.ndarray, height: int, width: int) -> np.ndarray:
    """RGB [h, w, 3] (uint8, uint16 or float) -> float32 [3, height, width] in [0, 1] (channels
    first in the input's dtype, a quarter of float32's bytes for uint8, then one pass to float)."""
    return to_unit_float(np.ascontiguousarray(resize(rgb, width, height).transpose(2, 0, 1)))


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


def to_rgb8(image: np.ndarray, order: ChannelOrder = "rgb") -> np.ndarray:
    """RGB uint8 (H, W, 3) for display and point-cloud colours (16-bit and float rescaled)."""
    rgb = to_rgb(image, order)
    if rgb.dtype == np.uint8:
        return rgb
    return np.clip(np.rint(to_unit_float(rgb) * 255.0), 0, 255).astype(np.uint8)
