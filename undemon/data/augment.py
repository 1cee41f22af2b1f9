"""Training augmentation (docs/DESIGN.md section 7), numpy, applied identically to every image of a snippet.

Each with p = 0.5: horizontal flip (flip all images and swap left and right; cx -> W - 1 - cx, the
mirror of the principal point with pixel centres at integer coordinates, ``undemon.geometry.warp``),
brightness in [0.5, 2.0], gamma in [0.8, 1.2], per-channel colour in [0.8, 1.2]; clipped to [0, 1].
These are the paper's. ``wide`` adds two more, each with p = 0.5, drawn after the paper's so that
the paper's draws stay the same: contrast in [0.5, 1.6] about the snippet's mean grey level, and
saturation in [0.4, 1.6] (a blend with each pixel's grey level). Real street photographs have
deeper shadows and brighter skies than the synthetic drives; the model should not read depth
from the contrast. ``sharpness`` adds, with p = 0.5 and drawn after all of those, a change of the
images' sharpness: half the time a Gaussian blur of sigma in [0.5, 1.5] px, half the time an unsharp
mask (x + a (x - blur_1px(x)), a in [0.3, 1.5]). A real camera's optics, focus and motion blur set
how fine the texture is, so the model should not read depth from it. ``grey`` (a probability, drawn
after all of those) turns the whole snippet grey: each image's grey level in all three channels,
as the runtime feeds a grey camera's frames, so that one network serves colour and grey cameras.

The flip mirrors about the image centre by default (the paper, monodepth2), which moves the
principal point from cx to W - 1 - cx: a camera whose cx is off centre (KITTI's is 2.3 px left of
the centre at 256 wide) then appears as two cameras, and the PoseNet, which never sees K, reads
the difference as a turn. ``flip_about="principal-point"`` mirrors about the principal point
instead, to the nearest pixel so that no column is resampled: pixel x shows column s - x with
s = round(2 cx), the new cx is s - cx (within half a pixel of cx), and the |s - (W - 1)| columns
that fall outside the image repeat the edge column.
"""

from __future__ import annotations

import cv2
import numpy as np

__all__ = ["augment_snippet", "COLOUR_AUGMENTS", "FLIP_CENTRES"]

FLIP_CENTRES = ("centre", "principal-point")  # what the horizontal flip mirrors about
COLOUR_AUGMENTS = ("paper", "wide")  # the paper's colour changes, or those plus contrast and saturation
CONTRAST_RANGE = (0.5, 1.6)
SATURATION_RANGE = (0.4, 1.6)
BLUR_SIGMA_RANGE = (0.5, 1.5)  # pixels at the training size
SHARPEN_RANGE = (0.3, 1.5)  # unsharp-mask amount, about a 1 px Gaussian
_GREY = np.array([0.299, 0.587, 0.114], np.float32)  # RGB weights of the grey level


def augment_snippet(left: np.ndarray, right: np.ndarray, K: np.ndarray, rng: np.random.Generator,
                    wide: bool = False, sharpness: bool = False, flip_about: str = "centre",
                    grey: float = 0.0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Augment a stereo snippet.

    Args:
        left, right: [n, 3, H, W] float32 in [0, 1].
        K: [3, 3] intrinsics at the same size.
        rng: the sample's generator (seeded per sample for exact replay).
        wide: add contrast and saturation changes to the paper's.
        sharpness: add a blur or sharpening, the same for every image.
        flip_about: "centre" (cx -> W - 1 - cx) or "principal-point" (cx kept within half a pixel).
        grey: probability in [0, 1] of turning the snippet grey (0: no draw, the other draws unchanged).
    Returns:
        (left, right, K) augmented; inputs are not modified.
    """
    flip, bright, gamma, colour = rng.random(4) < 0.5
    brightness = rng.uniform(0.5, 2.0)
    gamma_value = rng.uniform(0.8, 1.2)
    colours = rng.uniform(0.8, 1.2, size=3).astype(np.float32)
    contrast = saturation = False
    if wide:
        contrast, saturation = rng.random(2) < 0.5
        contrast_value = np.float32(rng.uniform(*CONTRAST_RANGE))
        saturation_value = np.float32(rng.uniform(*SATURATION_RANGE))
    sharpness_change = False
    if sharpness:  # drawn last, so the other draws stay those of the same seed without it
        sharpness_change, blur = rng.random(2) < 0.5
        blur_sigma = float(rng.uniform(*BLUR_SIGMA_RANGE))
        sharpen_amount = np.float32(rng.uniform(*SHARPEN_RANGE))
    to_grey = grey > 0 and rng.random() < grey  # drawn last, for the same reason
    K = K.copy()
    if flip:
        width = left.shape[-1]
        axis = width - 1 if flip_about == "centre" else int(round(2.0 * float(K[0, 2])))
        columns = np.clip(axis - np.arange(width), 0, width - 1)  # the centre flip: W - 1 - x
        left, right = right[..., columns], left[..., columns]
        K[0, 2] = axis - K[0, 2]
    out = []
    for images in (left, right):
        x = np.ascontiguousarray(images, dtype=np.float32)
        if gamma:
            x = np.power(x, gamma_value)
        if bright:
            x = x * brightness
        if colour:
            x = x * colours[None, :, None, None]
        out.append(np.clip(x, 0.0, 1.0).astype(np.float32))
    if contrast:  # one pivot for the whole snippet, so every image gets the same change
        pivot = np.mean([_grey(x).mean() for x in out], dtype=np.float32)
        out = [np.clip(pivot + contrast_value * (x - pivot), 0.0, 1.0) for x in out]
    if saturation:
        out = [_saturate(x, saturation_value) for x in out]
    if sharpness_change:
        out = [_gaussian(x, blur_sigma) if blur else _unsharp(x, sharpen_amount) for x in out]
    if to_grey:
        out = [np.repeat(_grey(x), 3, axis=1).astype(np.float32) for x in out]
    return out[0], out[1], K


def _gaussian(images: np.ndarray, sigma: float) -> np.ndarray:
    """Images [n, 3, H, W] each blurred by a Gaussian of ``sigma`` pixels (edges replicated)."""
    n, c, h, w = images.shape
    planes = np.ascontiguousarray(images.reshape(n * c, h, w).transpose(1, 2, 0))
    blurred = cv2.GaussianBlur(planes, (0, 0), sigma, borderType=cv2.BORDER_REPLICATE)
    return np.ascontiguousarray(blurred.reshape(h, w, n * c).transpose(2, 0, 1).reshape(n, c, h, w))


def _unsharp(images: np.ndarray, amount: np.float32) -> np.ndarray:
    """Images [n, 3, H, W] sharpened: x + amount (x - blur_1px(x)), clipped to [0, 1]."""
    return np.clip(images + amount * (images - _gaussian(images, 1.0)), 0.0, 1.0).astype(np.float32)


def _saturate(images: np.ndarray, factor: np.float32) -> np.ndarray:
    """RGB images [n, 3, H, W] blended with their grey level: 0 gives grey, 1 the input."""
    grey = _grey(images)
    return np.clip(grey + factor * (images - grey), 0.0, 1.0)


def _grey(images: np.ndarray) -> np.ndarray:
    """Grey level [n, 1, H, W] of RGB images [n, 3, H, W]."""
    return np.einsum("c,nchw->nhw", _GREY, images)[:, None]
