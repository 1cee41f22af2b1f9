"""The ``*-terraced`` presets: the leafy presets with some sides of the residential streets built as
terraced rows at the sidewalk; everything else the leafy preset's drive."""

from __future__ import annotations

import numpy as np
import pytest
from synth_drives import LOOKUP_M, assert_same_drive, frontage_from_curb

from undemon.cli.synth import PRESET_NAMES
from undemon.data.synth import make_sequence
from undemon.data.synth.presets import PRESETS
from undemon.data.synth.scene import BOX, BUILDING, HEDGE, TERRACE_HEIGHT_M, TERRACE_SETBACK_M
from undemon.data.synth.sequence import drive_layout

FRAMES = 30
EDGE_M = 2.6  # a residential sidewalk's outer edge behind the curb (sidewalks 1.4-2.6 m, room for 2.6)


@pytest.fixture(scope="module")
def pairs() -> list[tuple]:
    """train-terraced's and train-leafy's first six residential drives (seed 0)."""
    ks = [k for k in range(40) if drive_layout(0, k, FRAMES, "train-terraced").residential][:6]
    return [(make_sequence(0, k, FRAMES, 48, 160, preset="train-terraced", photos=False),
             make_sequence(0, k, FRAMES, 48, 160, preset="train-leafy", photos=False)) for k in ks]


def test_the_terraced_presets_are_the_leafy_presets_streams_and_streets() -> None:
    for terraced, leafy in (("train-terraced", "train-leafy"), ("heldout-terraced", "heldout-leafy")):
        assert terraced in PRESET_NAMES and PRESETS[terraced].terraced_rows and not PRESETS[leafy].terraced_rows
        assert PRESETS[terraced].stream == PRESETS[leafy].stream and PRESETS[terraced].leafy_gardens
        assert [drive_layout(0, k, FRAMES, terraced) for k in range(30)] == [
            drive_layout(0, k, FRAMES, leafy) for k in range(30)]


def test_a_terraced_side_stands_at_the_sidewalk_and_the_other_sides_stay(pairs) -> None:
    rows = kept = 0
    for terraced, leafy in pairs:
        for side in (1.0, -1.0):
            near, far = (frontage_from_curb(seq, side, (BUILDING,)) for seq in (terraced, leafy))
            assert far.min() >= EDGE_M + 1.5 - LOOKUP_M  # front gardens of 1.5 m or more
            if near.max() <= EDGE_M + TERRACE_SETBACK_M[1] + LOOKUP_M:  # a row
                assert near.min() >= EDGE_M + TERRACE_SETBACK_M[0] - LOOKUP_M and len(near) >= 3
                rows += 1
            else:  # a side left as it was: its houses where they were
                np.testing.assert_allclose(np.sort(near), np.sort(far))
                kept += 1
        np.testing.assert_array_equal(terraced.trajectory.poses, leafy.trajectory.poses)
    assert rows >= 3 and kept >= 3  # of 12 sides, each a row with probability TERRACE_SHARE


def test_the_rows_are_three_to_five_storeys_with_a_town_streets_boxes_instead_of_gardens(pairs) -> None:
    terraced, leafy = next((t, f) for t, f in pairs if not np.array_equal(t.scene.corners, f.scene.corners))
    ground = terraced.scene.ground_y
    heights = ground - terraced.scene.y_top[terraced.scene.kind == BUILDING]
    assert heights.max() > 13.0 and heights.max() <= TERRACE_HEIGHT_M[1] + 1e-6  # leafy houses: 6-13 m
    assert (terraced.scene.kind == HEDGE).sum() < (leafy.scene.kind == HEDGE).sum()
    assert (terraced.scene.kind == BOX).sum() > (leafy.scene.kind == BOX).sum()  # bins and crates on its sidewalk
    assert not np.array_equal(terraced.render(5).left, leafy.render(5).left)


def test_a_street_that_is_not_residential_is_the_leafy_presets_drive_pixel_for_pixel() -> None:
    k = next(k for k in range(40) if not drive_layout(0, k, FRAMES, "heldout-terraced").residential)
    assert_same_drive("heldout-terraced", "heldout-leafy", k)
