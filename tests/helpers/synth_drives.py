"""Two presets' renders of one drive compared, for presets that change only some streets."""

from __future__ import annotations

import numpy as np

from undemon.data.synth import make_sequence

__all__ = ["assert_same_drive"]


def assert_same_drive(preset: str, base: str, index: int, frames: int = 3, height: int = 32,
                      width: int = 96) -> tuple:
    """Assert that drive ``index`` (seed 0, no photos) of ``preset`` is ``base``'s drive, pixel for pixel:
    the same prisms and trajectory, and every frame's left and right images and depth. Returns both
    sequences (``preset``'s first)."""
    a = make_sequence(0, index, frames, height, width, preset=preset, photos=False)
    b = make_sequence(0, index, frames, height, width, preset=base, photos=False)
    np.testing.assert_array_equal(a.scene.corners, b.scene.corners)
    np.testing.assert_array_equal(a.scene.y_top, b.scene.y_top)
    np.testing.assert_array_equal(a.trajectory.poses, b.trajectory.poses)
    for i in range(frames):
        ra, rb = a.render(i), b.render(i)
        np.testing.assert_array_equal(ra.left, rb.left)
        np.testing.assert_array_equal(ra.right, rb.right)
        np.testing.assert_array_equal(ra.depth, rb.depth)
    return a, b
