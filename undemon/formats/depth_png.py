"""KITTI 16-bit PNG depth / disparity maps: stored value = round(value * 256), 0 = invalid.

Depth in metres (largest storable 255.996 m), disparity in pixels. NaN, inf and values <= 0
are written as 0; values above 65535 / 256 are clipped to 65535.
"""

from __future__ import annotations

import os
from pathlib import Path

import cv2
import numpy as np

from undemon.atomic import atomic_write_bytes
from undemon.errors import BadInputError, OutputError
from undemon.formats.image_check import image_size_from_header

__all__ = ["write_depth_png", "read_depth_png", "write_disparity_png", "read_disparity_png",
           "encode_png16", "SCALE"]

SCALE = 256.0
#: zlib level 1 with the "up" row filter: cheaper to encode than OpenCV's default settings for a
#: file about as small on depth maps (lossless either way)
PNG16_PARAMS = (cv2.IMWRITE_PNG_COMPRESSION, 1, cv2.IMWRITE_PNG_FILTER, cv2.IMWRITE_PNG_FILTER_UP)


def encode_png16(values: np.ndarray, path: str | os.PathLike[str] = "<array>") -> bytes:
    """[H, W] float values -> bytes of a 16-bit PNG with round(value * 256), 0 = invalid."""
    v = np.asarray(values)
    if v.ndim != 2 or v.size == 0:
        raise BadInputError(f"{path}: map has shape {v.shape}, expected [H, W]")
    # in the input's precision (float32 maps stay float32: no float64 copies)
    dtype = np.float32 if v.dtype == np.float32 else np.float64
    scaled = np.multiply(v, dtype(SCALE), dtype=dtype)
    scaled[~(scaled > 0)] = 0.0  # NaN and values <= 0 (also -inf); +inf is clipped, then zeroed
    scaled[np.isposinf(scaled)] = 0.0
    np.rint(scaled, out=scaled)
    out = np.minimum(scaled, 65535.0).astype(np.uint16)
    success, buf = cv2.imencode(".png", out, list(PNG16_PARAMS))
    if not success:
        raise OutputError(f"{path}: PNG encoding failed")
    return buf.tobytes()


def write_depth_png(path: str | os.PathLike[str], depth_m: np.ndarray) -> None:
    """Write [H, W] depth in metres as a KITTI 16-bit PNG, atomically."""
    atomic_write_bytes(path, encode_png16(depth_m, path))


def read_depth_png(path: str | os.PathLike[str]) -> np.ndarray:
    """A KITTI 16-bit PNG -> [H, W] float32 value / 256 (metres for depth), 0 = invalid."""
    p = Path(path)
    if not p.is_file():
        raise BadInputError(f"{p}: depth/disparity PNG not found")
    data = p.read_bytes()
    image_size_from_header(data, p)  # truncated / corrupt PNG: a message, and nothing from libpng
    img = cv2.imdecode(np.frombuffer(data, np.uint8), cv2.IMREAD_UNCHANGED)
    if img is None:
        raise BadInputError(f"{p}: not a readable image")
    if img.dtype != np.uint16 or img.ndim != 2:
        raise BadInputError(f"{p}: not a 16-bit single-channel PNG (got {img.dtype}, shape {img.shape})")
    return img.astype(np.float32) / np.float32(SCALE)


def write_disparity_png(path: str | os.PathLike[str], disparity_px: np.ndarray) -> None:
    """Write [H, W] disparity in pixels as a KITTI 16-bit PNG (x256, 0 = invalid), atomically."""
    write_depth_png(path, disparity_px)


def read_disparity_png(path: str | os.PathLike[str]) -> np.ndarray:
    """A KITTI disparity PNG (e.g. ``disp_noc_0/*_10.png``) -> [H, W] float32 pixels, 0 = invalid."""
    return read_depth_png(path)
