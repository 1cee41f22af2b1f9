"""Image reading and preprocessing to the networks' input convention (numpy + OpenCV).

Decoding: 8-bit gray, RGB and RGBA PNGs (KITTI's frames) go through ``imagecodecs`` where it is
installed (a default dependency: 8-12% less CPU than OpenCV's decoder on a 1242x375 frame, which
``undemon-bench`` prints for both, ``benchmarks/runtime-2026-12-15/summary.md``; it releases the GIL, so
decoding threads run in parallel); every other file, and every PNG without imagecodecs, through
OpenCV. Both give the same pixels.

Arrays in this package are RGB (H, W, 3), gray (H, W) or (H, W, 1), or RGBA (H, W, 4), of dtype
uint8 (0..255), uint16 (0..65535) or float (0..1). The networks take float32 RGB in [0, 1],
NCHW. Resizing is ``undemon.preprocess.resize``, the one the training loader uses (area
interpolation when either side shrinks, bilinear otherwise), and runs in the input's dtype
before the conversion to float (fast, and memory stays small for huge images; uint8 results
round to whole levels).
"""

from __future__ import annotations

import os
from functools import lru_cache
from pathlib import Path
from typing import Literal

import cv2
import numpy as np

from undemon.errors import BadInputError
from undemon.formats.image_check import (MAX_IMAGE_PIXELS, PNG_MAGIC, check_pixel_count, image_size_from_header,
                                          png_layout)
from undemon.formats.sequence import IMAGE_SUFFIXES
from undemon.preprocess import resize, to_chw_unit, to_unit_float

__all__ = ["IMAGE_SUFFIXES", "MAX_IMAGE_PIXELS", "read_image", "decode_image", "fast_png_decoder", "NO_FAST_PNG_ENV", "to_rgb",
           "to_rgb8", "resize", "to_unit_float", "to_network_input", "ChannelOrder"]

ChannelOrder = Literal["rgb", "bgr"]

#: set to "1" to decode every image with OpenCV (tests and the benchmark compare the two decoders)
NO_FAST_PNG_ENV = "UNDEMON_NO_FAST_PNG"


@lru_cache(maxsize=1)
def _imagecodecs():  # noqa: ANN202 - the module, or None when it is not installed
    """imagecodecs, imported on the first PNG (not at ``import undemon.runtime``)."""
    try:
        import imagecodecs
    except ImportError:  # installed without it: OpenCV decodes everything
        return None
    return imagecodecs


def fast_png_decoder() -> str | None:
    """Name and version of the fast PNG decoder ``read_image`` uses ("imagecodecs 2026.3.6"), or None."""
    module = _imagecodecs()
    return None if module is None else f"imagecodecs {module.__version__}"


def _decode_png_fast(data: bytes) -> np.ndarray | None:
    """RGB (H, W, 3) or gray (H, W) uint8 of an 8-bit gray / RGB / RGBA PNG via imagecodecs (alpha
    dropped); None for any other PNG (16-bit, palette, gray + alpha, interlaced, with an eXIf
    orientation chunk), or without imagecodecs: OpenCV decodes those."""
    codecs = _imagecodecs() if os.environ.get(NO_FAST_PNG_ENV) != "1" else None
    if codecs is None:
        return None
    layout = png_layout(data)
    if layout is None or layout.bit_depth != 8 or layout.interlaced or layout.has_exif \
            or layout.colour_type not in (0, 2, 6):
        return None
    try:
        image = codecs.png_decode(data)
    except Exception:  # noqa: BLE001 - imagecodecs.PngError and friends: OpenCV's error path reports it
        return None
    if image.ndim == 3 and image.shape[2] == 4:
        return np.ascontiguousarray(image[:, :, :3])
    return image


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
    return decode_image(data, p)


def decode_image(data: bytes, name: str | os.PathLike[str] = "image") -> np.ndarray:
    """``read_image`` of a file's bytes (an upload): RGB (H, W, 3) or gray (H, W), uint8 or uint16.

    Raises BadInputError naming ``name`` for empty data, a truncated or corrupt PNG / JPEG, an
    image larger than ``MAX_IMAGE_PIXELS`` (checked from the header, before decoding) or
    anything OpenCV cannot decode.
    """
    p = name
    if not data:
        raise BadInputError(f"{p}: image file is empty (0 bytes)")
    image_size_from_header(data, p)  # truncated / corrupt PNG and JPEG, oversized images: before decoding
    if data.startswith(PNG_MAGIC):
        fast = _decode_png_fast(data)
        if fast is not None:
            return fast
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
    return to_chw_unit(to_rgb(image, order), height, width)[None]


def to_rgb8(image: np.ndarray, order: ChannelOrder = "rgb") -> np.ndarray:
    """RGB uint8 (H, W, 3) for display and point-cloud colours (16-bit and float rescaled)."""
    rgb = to_rgb(image, order)
    if rgb.dtype == np.uint8:
        return rgb
    return np.clip(np.rint(to_unit_float(rgb) * 255.0), 0, 255).astype(np.uint8)
