"""The ``*-narrow`` presets: the terraced presets with half of the sides of the residential streets
narrow (no parking, a narrow sidewalk, the frontage right behind it); every other street the
terraced preset's, pixel for pixel."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pytest
from synth_drives import LOOKUP_M, assert_same_drive, first_drive, frontage_from_curb

from undemon.cli.synth import PRESET_NAMES
from undemon.data.synth import make_sequence
from undemon.data.synth.presets import PRESETS
from undemon.data.synth.scene import BUILDING, HEDGE, NARROW_SIDEWALK_M, ROOM_M, WALL, RoadLayout
from undemon.data.synth.sequence import drive_layout

FRAMES = 30
WALL_M = 0.4     # the thickest garden wall, whose back stands at the sidewalk's outer edge
FRONTAGE = (BUILDING, HEDGE, WALL)


def _drive(preset: str, fits: Callable[[RoadLayout], bool]) -> int:
    """The first drive (seed 0) of ``preset`` whose road layout ``fits``."""
    return first_drive(preset, fits, FRAMES, 60)


def test_the_narrow_presets_are_the_terraced_presets_streams() -> None:
    for narrow, terraced in (("train-narrow", "train-terraced"), ("heldout-narrow", "heldout-terraced")):
        assert narrow in PRESET_NAMES and PRESETS[narrow].narrow_sides and not PRESETS[terraced].narrow_sides
        assert PRESETS[narrow].stream == PRESETS[terraced].stream and PRESETS[narrow].terraced_rows
        for k in range(30):
            a, b = drive_layout(0, k, FRAMES, narrow), drive_layout(0, k, FRAMES, terraced)
            assert a.residential == b.residential and a.lane_width == b.lane_width
            assert (a == b) == (a.narrow == (False, False))  # a street without a narrow side is the same street
            assert a.residential or a.narrow == (False, False)


def test_a_narrow_side_has_no_parking_lane() -> None:
    shares = []
    for k in range(60):
        a, b = drive_layout(0, k, FRAMES, "train-narrow"), drive_layout(0, k, FRAMES, "train-terraced")
        if a.residential:
            shares.extend(a.narrow)
            assert not a.narrow[0] or a.curb_right == pytest.approx(a.lane_width / 2 + 0.4)
            assert not a.narrow[1] or a.curb_left == pytest.approx(min(a.edge_lines) - 0.4)
            assert a.narrow[0] or a.curb_right == b.curb_right
    assert 0.3 < np.mean(shares) < 0.7  # each side narrow with probability NARROW_SHARE


def test_the_frontage_of_a_narrow_side_stands_at_its_sidewalk() -> None:
    k = _drive("train-narrow", lambda lay: lay.residential and lay.narrow[0] != lay.narrow[1])
    seq = make_sequence(0, k, FRAMES, 48, 160, preset="train-narrow", photos=False)
    for side, narrow in zip((1.0, -1.0), seq.scene.road.narrow):
        gaps = frontage_from_curb(seq, side, FRONTAGE)
        if narrow:  # nothing on the sidewalk, and the frontage right behind it
            assert NARROW_SIDEWALK_M[0] - WALL_M - LOOKUP_M <= gaps.min() <= NARROW_SIDEWALK_M[1] + LOOKUP_M
        else:
            assert gaps.min() >= ROOM_M - WALL_M - LOOKUP_M
    terraced = make_sequence(0, k, FRAMES, 48, 160, preset="train-terraced", photos=False)
    assert not np.array_equal(seq.render(5).left, terraced.render(5).left)


def test_a_street_without_a_narrow_side_is_the_terraced_presets_drive_pixel_for_pixel() -> None:
    k = _drive("heldout-narrow", lambda lay: lay.residential and lay.narrow == (False, False))
    assert_same_drive("heldout-narrow", "heldout-terraced", k)
