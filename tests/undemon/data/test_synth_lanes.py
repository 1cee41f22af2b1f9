"""The ``*-lanes`` presets: the narrow presets with a share of the residential streets drawn as
one-lane lanes between garages, board fences, hedges and houses; every other street the narrow
preset's, pixel for pixel."""

from __future__ import annotations

import dataclasses
from collections.abc import Callable

import numpy as np
import pytest
from synth_drives import LOOKUP_M, assert_same_drive, first_drive, frontage_from_curb

from undemon.cli.synth import PRESET_NAMES
from undemon.data.synth import make_sequence
from undemon.data.synth.lanes import FENCE_HEIGHT_M, GARAGE_HEIGHT_M, LANE_SIDEWALK_M, LANE_WIDTH_M
from undemon.data.synth.path import make_street, make_trajectory
from undemon.data.synth.presets import PRESETS
from undemon.data.synth.scene import BOX, BUILDING, HEDGE, WALL, RoadLayout
from undemon.data.synth.sequence import drive_layout
from undemon.data.synth.shade import _paint_coverage

FRAMES = 30
DOOR_M = 0.08    # a garage door stands this far in front of its garage
FRONTAGE = (BUILDING, BOX, HEDGE, WALL)


def _drive(preset: str, fits: Callable[[RoadLayout], bool]) -> int:
    """The first drive (seed 0) of ``preset`` whose road layout ``fits``."""
    return first_drive(preset, fits, FRAMES, 80)


def _lane_sequence():
    return make_sequence(0, _drive("train-lanes", lambda lay: lay.single_lane), FRAMES, 48, 160,
                         preset="train-lanes", photos=False)


def test_the_lane_presets_are_the_narrow_presets_streams() -> None:
    for lanes, narrow in (("train-lanes", "train-narrow"), ("heldout-lanes", "heldout-narrow")):
        assert lanes in PRESET_NAMES and PRESETS[lanes].single_lanes and not PRESETS[narrow].single_lanes
        assert PRESETS[lanes].stream == PRESETS[narrow].stream and PRESETS[lanes].narrow_sides
        for k in range(30):
            a, b = drive_layout(0, k, FRAMES, lanes), drive_layout(0, k, FRAMES, narrow)
            assert a.residential == b.residential
            assert (a == b) == (not a.single_lane)  # a street that is not a lane is the same street
            assert a.residential or not a.single_lane


def test_a_lane_is_one_lane_without_painted_lines() -> None:
    shares = []
    for k in range(80):
        lay = drive_layout(0, k, FRAMES, "train-lanes")
        if not lay.residential:
            continue
        shares.append(lay.single_lane)
        if lay.single_lane:
            assert LANE_WIDTH_M[0] <= lay.lane_width <= LANE_WIDTH_M[1] and lay.narrow == (True, True)
            assert lay.centre_line is None and lay.edge_lines == () and lay.lane_lines == () and lay.crossings == ()
            assert lay.curb_left == pytest.approx(-lay.lane_width / 2 - 0.4)  # no parking on the left
            assert lay.curb_right in (pytest.approx(lay.lane_width / 2 + 0.4), pytest.approx(lay.lane_width / 2 + 2.3))
            v = np.linspace(lay.curb_left, lay.curb_right, 200)
            u = np.linspace(0.0, 100.0, 200)
            paint = _paint_coverage(u, v, np.full(200, 0.01), np.full(200, 0.01), lay)
            assert not paint.any()
    assert 0.15 < np.mean(shares) < 0.55  # LANE_SHARE of the residential streets


def test_the_camera_keeps_to_the_centre_of_a_lane() -> None:
    street = make_street(np.random.default_rng(0), length_ahead=400.0)
    eager = dataclasses.replace(PRESETS["train-lanes"], lane_change_probability=1.0)
    changing, kept = (make_trajectory(np.random.default_rng(1), street, 100, eager, lane_width=3.0, lanes=1,
                                      lane_changes=changes) for changes in (True, False))
    assert np.any(changing.lane_v != 0.0) and np.all(kept.lane_v == 0.0)
    assert np.all(_lane_sequence().trajectory.lane_v == 0.0)


def test_a_lanes_frontage_stands_at_its_sidewalk_with_garages_and_fences() -> None:
    seq = _lane_sequence()
    for side in (1.0, -1.0):
        gaps = frontage_from_curb(seq, side, FRONTAGE)
        assert LANE_SIDEWALK_M[0] - DOOR_M - LOOKUP_M <= gaps.min() <= LANE_SIDEWALK_M[1] + LOOKUP_M
    scene = seq.scene
    heights = scene.y_bottom - scene.y_top
    fences = (scene.kind == BOX) & (heights >= FENCE_HEIGHT_M[0] - 1e-6) & (heights <= FENCE_HEIGHT_M[1] + 1e-6)
    garages = (scene.kind == BUILDING) & (heights >= GARAGE_HEIGHT_M[0] - 1e-6) & (heights <= GARAGE_HEIGHT_M[1] + 1e-6)
    assert fences.sum() > 3 and garages.sum() > 3 and (scene.kind == WALL).sum() >= garages.sum()


def test_a_street_that_is_not_a_lane_is_the_narrow_presets_drive_pixel_for_pixel() -> None:
    k = _drive("heldout-lanes", lambda lay: lay.residential and not lay.single_lane)
    assert_same_drive("heldout-lanes", "heldout-narrow", k)
    lane = _drive("train-lanes", lambda lay: lay.single_lane)
    a = make_sequence(0, lane, 3, 32, 96, preset="train-lanes", photos=False)
    b = make_sequence(0, lane, 3, 32, 96, preset="train-narrow", photos=False)
    assert not np.array_equal(a.render(1).left, b.render(1).left)
