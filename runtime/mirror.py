"""Test-time mirroring: run a network on an image and on its left-right mirror, and average.

Depth (``mirror_blend``): the disparity of the mirrored image, mirrored back, is averaged with the
disparity of the image, except near the side edges, where each map has the edge artefacts of a
left view (no right view saw what is there): within 5% of the width of the left edge only the
mirrored image's disparity is used, within 5% of the right edge only the image's own, with linear
ramps over the next 5% (the post-processing of Godard et al., CVPR 2017).

Pose (``mirror_about``): the frames are mirrored about the camera's principal point (x -> 2 cx - x),
so that the mirrored frames are what a camera with the same intrinsics would see of the mirrored
world; its motion, mirrored back (``undemon.runtime.transforms.mirror_transform``), estimates the
original camera's motion.
"""

from __future__ import annotations

import cv2
import numpy as np

from undemon.errors import BadInputError

__all__ = ["mirror_blend", "mirror_about", "map_columns", "EDGE_FRACTION"]

EDGE_FRACTION = 0.05  # fraction of the width at each side edge taken from one map only, and the ramp's length


def mirror_blend(own: np.ndarray, mirrored_back: np.ndarray) -> np.ndarray:
    """Blend [H, W] disparities (fraction of width): ``own`` of the image and ``mirrored_back``, the
    mirrored image's disparity mirrored back; float32 [H, W]. The blend commutes with mirroring:
    ``mirror_blend(b[:, ::-1], a[:, ::-1]) == mirror_blend(a, b)[:, ::-1]``."""
    a = np.asarray(own, dtype=np.float32)
    b = np.asarray(mirrored_back, dtype=np.float32)
    if a.ndim != 2 or a.shape != b.shape:
        raise BadInputError(f"mirror_blend: two [H, W] maps of one size expected, got {a.shape} and {b.shape}")
    x = np.linspace(0.0, 1.0, a.shape[1], dtype=np.float32)
    take_mirrored = np.clip(1.0 - (x - EDGE_FRACTION) / EDGE_FRACTION, 0.0, 1.0)  # 1 at the left edge
    take_own = take_mirrored[::-1]
    mean = 0.5 * (a + b)
    return (take_own * a + take_mirrored * b + (1.0 - take_own - take_mirrored) * mean).astype(np.float32)


def mirror_about(frame: np.ndarray, cx: float, channels_last: bool = False) -> np.ndarray:
    """``frame`` (float32 [3, H, W], or [H, W, 3] with ``channels_last``) mirrored about column
    ``cx`` (pixels, pixel centres at integers): pixel x takes the value at 2 cx - x, by linear
    interpolation; columns whose source lies outside the image repeat the edge."""
    return map_columns(frame, -1.0, 2.0 * float(cx), channels_last, "mirror_about")


def map_columns(frame: np.ndarray, scale: float, offset: float, channels_last: bool = False,
                caller: str = "map_columns") -> np.ndarray:
    """``frame`` (float32 [3, H, W], or [H, W, 3] with ``channels_last``) with column x moved to
    scale x + offset (pixels, pixel centres at integers; rows unchanged), by linear interpolation;
    columns whose source lies outside the image repeat the edge. ``caller`` names the function in
    the error for a frame of another shape."""
    f = np.asarray(frame, dtype=np.float32)
    if f.ndim != 3:
        raise BadInputError(f"{caller}: a [3, H, W] or [H, W, 3] frame expected, got {f.shape}")
    hwc = f if channels_last else f.transpose(1, 2, 0)
    h, w = hwc.shape[:2]
    m = np.array([[float(scale), 0.0, float(offset)], [0.0, 1.0, 0.0]])
    out = cv2.warpAffine(np.ascontiguousarray(hwc), m, (w, h), flags=cv2.INTER_LINEAR,
                         borderMode=cv2.BORDER_REPLICATE)
    out = out.reshape(h, w, -1)
    return out if channels_last else np.ascontiguousarray(out.transpose(2, 0, 1))
