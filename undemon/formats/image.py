"""Reading image files (numpy + OpenCV, torch-free): the one reader of the runtime and the training data.

Decoding: 8-bit gray, RGB and RGBA PNGs (KITTI's frames) go through ``imagecodecs`` where it is
installed (a default dependency: less CPU than OpenCV's decoder, which ``undemon-bench`` prints
for both, ``benchmarks/runtime-2026-12-15/summary.md``; it releases the GIL, so decoding threads
run in parallel); every other file, and every PNG without imagecodecs, through OpenCV. Both give
the same pixels. Bad files are one ``BadInputError`` line naming the file.
"""

from __future__ import annotations

import os
from functools import lru_cache
from pathlib import Path

import cv2
import numpy as np

from undemon.errors import BadInputError
from undemon.formats.image_check import PNG_MAGIC, check_pixel_count, image_size_from_header, png_layout

__all__ = ["read_image", "image_size", "decode_image", "fast_png_decoder", "NO_FAST_PNG_ENV"]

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
    return decode_image(_file_bytes(p), p)


def image_size(path: str | os.PathLike[str]) -> tuple[int, int]:
    """(width, height) of an image file: from its PNG / JPEG header (checked, not decoded), other
    formats decoded; BadInputError naming the file as ``read_image``."""
    p = Path(path)
    data = _file_bytes(p)
    size = image_size_from_header(data, p)
    if size is None:
        image = decode_image(data, p)
        size = (int(image.shape[1]), int(image.shape[0]))
    return size


def _file_bytes(p: Path) -> bytes:
    if not p.is_file():
        raise BadInputError(f"{p}: image not found" if not p.exists() else f"{p}: not an image file (a folder?)")
    try:
        return p.read_bytes()
    except OSError as exc:
        raise BadInputError(f"{p}: cannot read image: {exc.strerror or exc}") from None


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
