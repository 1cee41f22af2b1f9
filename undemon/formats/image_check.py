"""Structure checks of PNG and JPEG bytes before they reach the decoder.

libpng prints ``libpng error: ...`` on stderr for every truncated or corrupt PNG, and OpenCV
logs its own warnings, even though the decode only returns None. Walking the file's structure in
Python first (PNG: every chunk's length and CRC up to ``IEND``; JPEG: the marker segments up to
the first scan, then an end-of-image marker) catches truncated and corrupt files cheaply
(a CRC pass costs ~1 ms per MB) with a message naming the problem, and gives the image size from
the header, so that oversized images are refused before any pixel is decoded. Other formats
(BMP, TIFF, WebP, PNM) go straight to OpenCV.

Example::

    size = image_size_from_header(path.read_bytes(), path)   # (width, height) or None
"""

from __future__ import annotations

import os
import zlib
from dataclasses import dataclass

from undemon.errors import BadInputError

__all__ = ["PNG_MAGIC", "JPEG_MAGIC", "MAX_IMAGE_PIXELS", "image_size_from_header", "check_pixel_count",
           "PngLayout", "png_layout"]

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"
JPEG_MAGIC = b"\xff\xd8\xff"
#: largest image accepted (pixels): 50 megapixels, e.g. 8660 x 5773. The depth outputs of one image
#: cost about 40 bytes per pixel at full resolution (2 GB here); downscale larger images first.
MAX_IMAGE_PIXELS = 50_000_000

# JPEG start-of-frame markers (baseline, extended, progressive, lossless; not DHT C4, JPG C8, DAC CC)
_SOF = {0xC0, 0xC1, 0xC2, 0xC3, 0xC5, 0xC6, 0xC7, 0xC9, 0xCA, 0xCB, 0xCD, 0xCE, 0xCF}
_STANDALONE = {0x01, *range(0xD0, 0xD8)}  # TEM, RST0..7: no length field


def image_size_from_header(data: bytes, path: str | os.PathLike[str], max_pixels: int = MAX_IMAGE_PIXELS,
                           owner: str = "") -> tuple[int, int] | None:
    """(width, height) of PNG or JPEG ``data`` after checking its structure; None for other formats.

    Raises:
        BadInputError: naming ``path``, for a truncated or corrupt PNG / JPEG, or one larger
            than ``max_pixels`` (``check_pixel_count``; ``owner`` names whose limit it is).
    """
    if data.startswith(PNG_MAGIC):
        size = _png_size(memoryview(data), path)
    elif data.startswith(JPEG_MAGIC):
        size = _jpeg_size(data, path)
    else:
        return None
    check_pixel_count(size[0], size[1], path, max_pixels, owner)
    return size


@dataclass(frozen=True)
class PngLayout:
    """What a PNG's IHDR says about its pixels, and whether an eXIf chunk precedes the image data."""

    bit_depth: int
    colour_type: int  # 0 gray, 2 RGB, 3 palette, 4 gray + alpha, 6 RGBA
    interlaced: bool
    has_exif: bool


def png_layout(data: bytes) -> PngLayout | None:
    """The ``PngLayout`` of PNG ``data`` (None when it does not start with a PNG IHDR).

    Reads the header only; run ``image_size_from_header`` first for the structure checks.
    """
    if not data.startswith(PNG_MAGIC) or len(data) < 33 or data[12:16] != b"IHDR":
        return None
    first_idat = data.find(b"IDAT", 33)
    has_exif = data.find(b"eXIf", 33, first_idat if first_idat >= 0 else len(data)) >= 0
    return PngLayout(bit_depth=data[24], colour_type=data[25], interlaced=data[28] != 0, has_exif=has_exif)


def check_pixel_count(width: int, height: int, path: str | os.PathLike[str], max_pixels: int = MAX_IMAGE_PIXELS,
                      owner: str = "") -> None:
    """BadInputError naming ``path`` when ``width`` x ``height`` exceeds ``max_pixels``; the message
    cites that limit, as ``owner``'s when given (e.g. "the server's 16-megapixel limit")."""
    if width * height > max_pixels:
        whose = f"{owner}'s " if owner else ""
        raise BadInputError(f"{path}: image is {width}x{height} ({width * height / 1e6:.1f} megapixels), more than "
                            f"the {whose}{max_pixels / 1e6:g}-megapixel limit; downscale it first")


def _png_size(data: memoryview, path: str | os.PathLike[str]) -> tuple[int, int]:
    n = len(data)
    pos = len(PNG_MAGIC)
    size: tuple[int, int] | None = None
    seen_idat = False
    while True:
        if pos + 12 > n:
            raise BadInputError(f"{path}: truncated PNG (the file ends at byte {n} before the IEND chunk)")
        length = int.from_bytes(data[pos:pos + 4], "big")
        ctype = bytes(data[pos + 4:pos + 8])
        end = pos + 12 + length
        if length > 0x7FFFFFFF or not ctype.isalpha():
            raise BadInputError(f"{path}: corrupt PNG (invalid chunk header at byte {pos})")
        if end > n:
            raise BadInputError(f"{path}: truncated PNG (chunk {ctype.decode('ascii')} at byte {pos} needs "
                                f"{end} bytes, the file has {n})")
        if size is None and (ctype != b"IHDR" or length != 13):
            raise BadInputError(f"{path}: corrupt PNG (the first chunk is not a valid IHDR)")
        if zlib.crc32(data[pos + 4:end - 4]) != int.from_bytes(data[end - 4:end], "big"):
            raise BadInputError(f"{path}: corrupt PNG (CRC mismatch in chunk {ctype.decode('ascii')} at byte {pos})")
        if ctype == b"IHDR":
            width = int.from_bytes(data[pos + 8:pos + 12], "big")
            height = int.from_bytes(data[pos + 12:pos + 16], "big")
            if width == 0 or height == 0:
                raise BadInputError(f"{path}: corrupt PNG (image size {width}x{height})")
            size = (width, height)
        seen_idat |= ctype == b"IDAT"
        if ctype == b"IEND":
            if not seen_idat:
                raise BadInputError(f"{path}: corrupt PNG (no image data: IEND before any IDAT chunk)")
            assert size is not None
            return size
        pos = end


def _jpeg_size(data: bytes, path: str | os.PathLike[str]) -> tuple[int, int]:
    n = len(data)
    pos = 2
    size: tuple[int, int] | None = None
    while True:
        if pos >= n:
            raise BadInputError(f"{path}: truncated JPEG (the file ends at byte {n} before the image data)")
        if data[pos] != 0xFF:
            raise BadInputError(f"{path}: corrupt JPEG (no marker at byte {pos})")
        while pos < n and data[pos] == 0xFF:  # fill bytes
            pos += 1
        if pos >= n:
            raise BadInputError(f"{path}: truncated JPEG (the file ends at byte {n} inside a marker)")
        marker = data[pos]
        pos += 1
        if marker in _STANDALONE:
            continue
        if marker in (0xD8, 0xD9, 0x00):
            raise BadInputError(f"{path}: corrupt JPEG (unexpected marker 0x{marker:02X} before the image data)")
        if pos + 2 > n:
            raise BadInputError(f"{path}: truncated JPEG (the file ends at byte {n} inside a segment header)")
        seg = int.from_bytes(data[pos:pos + 2], "big")
        if seg < 2:
            raise BadInputError(f"{path}: corrupt JPEG (segment 0x{marker:02X} at byte {pos} has length {seg})")
        if pos + seg > n:
            raise BadInputError(f"{path}: truncated JPEG (segment 0x{marker:02X} at byte {pos} needs {pos + seg} "
                                f"bytes, the file has {n})")
        if marker in _SOF and size is None:
            if seg < 8:
                raise BadInputError(f"{path}: corrupt JPEG (frame header too short)")
            height = int.from_bytes(data[pos + 3:pos + 5], "big")
            width = int.from_bytes(data[pos + 5:pos + 7], "big")
            if width == 0:
                raise BadInputError(f"{path}: corrupt JPEG (image width 0)")
            size = (width, height)  # height 0: given later by a DNL marker
        if marker == 0xDA:  # start of scan: entropy-coded data follows
            if size is None:
                raise BadInputError(f"{path}: corrupt JPEG (image data before the frame header)")
            if data.find(b"\xff\xd9", pos + seg) < 0:
                raise BadInputError(f"{path}: truncated JPEG (no end-of-image marker after the image data)")
            return size
        pos += seg
