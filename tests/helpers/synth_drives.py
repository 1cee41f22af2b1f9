"""Two presets' renders of one drive compared, for presets that change only some streets; where a
street side's frontage stands."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from undemon.data.synth import make_sequence
from undemon.data.synth.scene import RoadLayout
from undemon.data.synth.sequence import SynthSequence, drive_layout

__all__ = ["assert_same_drive", "first_drive", "frontage_from_curb", "LOOKUP_M"]

LOOKUP_M = 0.15  # the street grid's bilinear look-up on a curve (metres)


def first_drive(preset: str, fits: Callable[[RoadLayout], bool], frames: int, drives: int = 80) -> int:
    """The first of the first ``drives`` drives (seed 0, ``frames`` frames) of ``preset`` whose road
    layout ``fits``."""
    return next(k for k in range(drives) if fits(drive_layout(0, k, frames, preset)))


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


def frontage_from_curb(seq: SynthSequence, side: float, kinds: tuple[int, ...]) -> np.ndarray:
    """[n] metres from the curb to the nearest corner of each prism of ``kinds`` on ``side`` (+1 right,
    -1 left) that stands beyond the curb (a barrier wall on the road is not frontage)."""
    scene = seq.scene
    corners = scene.corners[np.isin(scene.kind, kinds)]
    _, v = scene.uv.lookup(corners[..., 0], corners[..., 1])
    on_side = np.sign(v.mean(axis=1)) == side
    curb = scene.road.curb_right if side > 0 else -scene.road.curb_left
    gaps = np.abs(v[on_side]).min(axis=1) - curb
    return gaps[gaps > -LOOKUP_M]
