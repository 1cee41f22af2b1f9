"""Inputs for the export's equivalence check: seeded random tensors and real frames.

Real frames come from ``--check-image`` files, or else from the synthetic street generator
(``undemon.data.synth``) when it is installed; they exercise the value ranges of real images
that uniform noise does not.
"""

from __future__ import annotations

import os
from collections.abc import Sequence

import numpy as np

from undemon.runtime.image import read_image, to_network_input

__all__ = ["random_input", "image_frames", "synthetic_frames", "real_frames"]


def random_input(shape: Sequence[int], seed: int = 0) -> np.ndarray:
    """Uniform [0, 1) float32 tensor of ``shape`` (seeded)."""
    return np.random.default_rng(seed).random(tuple(shape), dtype=np.float32)


def image_frames(paths: Sequence[str | os.PathLike[str]], height: int, width: int) -> list[np.ndarray]:
    """Network inputs [3, height, width] of image files (BadInputError naming a bad file)."""
    return [to_network_input(read_image(p), height, width)[0] for p in paths]


def synthetic_frames(count: int, height: int, width: int) -> list[np.ndarray] | None:
    """``count`` consecutive synthetic street frames [3, height, width], or None without the generator."""
    try:
        from undemon.data.synth import render_sequence_frames  # type: ignore[attr-defined]
    except ImportError:
        return None
    frames = render_sequence_frames(count, height, width)
    return [to_network_input(f, height, width)[0] for f in frames]


def real_frames(paths: Sequence[str | os.PathLike[str]], count: int, height: int,
                width: int) -> tuple[str, list[np.ndarray]] | None:
    """(label, at least ``count`` frames) from ``paths`` (cycled if fewer) or the generator; None if neither."""
    if paths:
        frames = image_frames(paths, height, width)
        label = "check image" + ("s" if len(paths) > 1 else "")
    else:
        synth = synthetic_frames(count, height, width)
        if synth is None:
            return None
        frames, label = synth, "synthetic street frame"
    while len(frames) < count:
        frames = frames + frames
    return label, frames
