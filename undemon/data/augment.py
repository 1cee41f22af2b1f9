"""Training augmentation (DESIGN.md section 5), numpy, applied identically to every image of a snippet.

Each with p = 0.5: horizontal flip (flip all images and swap left and right; cx -> W - 1 - cx, the
mirror of the principal point with pixel centres at integer coordinates, ``undemon.geometry.warp``),
brightness in [0.5, 2.0], gamma in [0.8, 1.2], per-channel colour in [0.8, 1.2]; clipped to [0, 1].
"""

from __future__ import annotations

import numpy as np

__all__ = ["augment_snippet"]


def augment_snippet(left: np.ndarray, right: np.ndarray, K: np.ndarray,
                    rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Augment a stereo snippet.

    Args:
        left, right: [n, 3, H, W] float32 in [0, 1].
        K: [3, 3] intrinsics at the same size.
        rng: the sample's generator (seeded per sample for exact replay).
    Returns:
        (left, right, K) augmented; inputs are not modified.
    """
    flip, bright, gamma, colour = rng.random(4) < 0.5
    brightness = rng.uniform(0.5, 2.0)
    gamma_value = rng.uniform(0.8, 1.2)
    colours = rng.uniform(0.8, 1.2, size=3).astype(np.float32)
    K = K.copy()
    if flip:
        left, right = right[..., ::-1], left[..., ::-1]
        K[0, 2] = left.shape[-1] - 1 - K[0, 2]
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
    return out[0], out[1], K
