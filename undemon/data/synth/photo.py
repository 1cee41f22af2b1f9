"""Photographic textures from images bundled with scikit-image (``skimage.data``), loaded at run time.

Nothing is copied into this repository: ``load`` reads the named images from the installed
scikit-image (its wheel ships them; no download), converts them to linear float32 RGB and builds
a mip pyramid. Without scikit-image it raises BadInputError with a one-line message (the
procedural textures alone need nothing: ``--textures procedural``). ``sample`` looks a texture up
at surface coordinates in metres with a box-like footprint filter (trilinear mip mapping) and
mirrored repeat, so every view of a surface point sees nearly the same colour.
"""

from __future__ import annotations

import functools

import cv2
import numpy as np

from undemon.errors import BadInputError

__all__ = ["Photo", "load", "sample", "TRAIN_NAMES", "HELDOUT_NAMES"]

TRAIN_NAMES = ("brick", "grass", "gravel", "coffee", "chelsea", "astronaut", "camera")
HELDOUT_NAMES = ("rocket", "coins", "moon", "immunohistochemistry", "page")


class Photo:
    """A texture's mip levels (float32 [h, w, 3] linear RGB, level 0 = full size) and its name."""

    def __init__(self, name: str, image: np.ndarray) -> None:
        img = image.astype(np.float32) / 255.0
        if img.ndim == 2:
            img = np.repeat(img[..., None], 3, axis=2)
        img = img[..., :3] ** 2.2  # sRGB-ish -> linear
        levels = [np.ascontiguousarray(img)]
        while min(levels[-1].shape[:2]) > 8:
            levels.append(cv2.pyrDown(levels[-1]))
        self.name = name
        self.levels = levels
        self.height, self.width = img.shape[:2]
        self.mean = img.reshape(-1, 3).mean(axis=0)


@functools.cache
def load(name: str) -> Photo:
    """The scikit-image sample image ``name`` as a Photo; BadInputError if scikit-image is missing."""
    try:
        from skimage import data
    except ImportError:
        raise BadInputError("photographic textures need scikit-image (pip install scikit-image, part of the "
                            "undemon[train] extra); or render with --textures procedural") from None
    try:
        image = getattr(data, name)()
    except Exception as exc:  # noqa: BLE001 - a missing or undownloadable image
        raise BadInputError(f"scikit-image sample image {name!r} cannot be loaded ({exc})") from None
    return Photo(name, np.asarray(image))


def _mirror(x: np.ndarray, n: int) -> np.ndarray:
    period = 2 * (n - 1)
    x = np.mod(x, period)
    return np.where(x > n - 1, period - x, x)


def _bilinear(img: np.ndarray, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """[n, 3] bilinear samples of ``img`` at texel coordinates (x, y), mirrored repeat (OpenCV remap)."""
    h, w = img.shape[:2]
    n = x.size
    cols = 4096  # remap's maps must stay under 32767 columns
    pad = (-n) % cols
    mx = np.pad(_mirror(x, w).astype(np.float32), (0, pad)).reshape(-1, min(cols, n + pad))
    my = np.pad(_mirror(y, h).astype(np.float32), (0, pad)).reshape(-1, min(cols, n + pad))
    out = cv2.remap(img, mx, my, cv2.INTER_LINEAR, borderMode=cv2.BORDER_REFLECT_101)
    return out.reshape(-1, 3)[:n]


def sample(photo: Photo, a: np.ndarray, b: np.ndarray, footprint: np.ndarray, metres: float | np.ndarray) -> np.ndarray:
    """Colours [n, 3] of ``photo`` at surface coordinates (a, b) metres; the image spans ``metres`` across.

    ``footprint``: pixel size on the surface (metres) choosing the mip level. ``b`` grows upwards.
    """
    texel = np.asarray(metres, np.float64) / photo.width          # metres per texel at level 0
    x = np.asarray(a, np.float64) / texel
    y = (photo.height - 1) - np.asarray(b, np.float64) / texel
    lod = np.clip(np.log2(np.maximum(np.asarray(footprint, np.float64) / texel, 1e-6)), 0, len(photo.levels) - 1)
    lo = np.floor(lod).astype(np.int64)
    frac = (lod - lo).astype(np.float32)[:, None]
    out = np.zeros((x.size, 3), np.float32)
    for level in np.unique(lo):
        m = lo == level
        s0 = 2.0 ** level
        c0 = _bilinear(photo.levels[level], x[m] / s0, y[m] / s0)
        nxt = min(level + 1, len(photo.levels) - 1)
        c1 = _bilinear(photo.levels[nxt], x[m] / 2.0 ** nxt, y[m] / 2.0 ** nxt)
        out[m] = c0 + (c1 - c0) * frac[m]
    return out
