"""Frames of a random scene panning left, for the pose tests of the runtime's test-time options."""

from __future__ import annotations

import numpy as np


def panning_frames(n: int, h: int = 128, w: int = 256, seed: int = 0) -> list[np.ndarray]:
    """``n`` float32 [3, h, w] frames in [0, 1], each 8 px further along one random image."""
    rng = np.random.default_rng(seed)
    base = rng.uniform(0, 1, (3, h, w + 8 * n)).astype(np.float32)
    return [np.ascontiguousarray(base[:, :, 8 * i:8 * i + w]) for i in range(n)]
