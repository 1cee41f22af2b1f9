"""The ``*-leafy`` presets: the tall presets with tall hedges in every residential street and low
garden walls in front of half of them; everything else the tall preset's drive, pixel for pixel."""

from __future__ import annotations

import numpy as np
import pytest
from synth_drives import assert_same_drive

from undemon.cli.synth import PRESET_NAMES
from undemon.data.synth import make_sequence
from undemon.data.synth.presets import PRESETS
from undemon.data.synth.props import TALL_HEDGE_HEIGHT_M
from undemon.data.synth.rig import CAMERA_HEIGHT_M
from undemon.data.synth.scene import GARDEN_WALL_HEIGHT_M, HEDGE, WALL
from undemon.data.synth.sequence import drive_layout

FRAMES = 30


def _first_drive(preset: str, residential: bool, close: bool | None = None) -> int:
    def fits(k: int) -> bool:
        layout = drive_layout(0, k, FRAMES, preset)
        return layout.residential == residential and (close is None or layout.close_frontage == close)
    return next(k for k in range(40) if fits(k))


@pytest.fixture(scope="module")
def pair() -> tuple:
    """The first residential drive of train-leafy (seed 0) whose street is not close, and train-tall's."""
    k = _first_drive("train-leafy", True, close=False)
    return (make_sequence(0, k, FRAMES, 48, 160, preset="train-leafy", photos=False),
            make_sequence(0, k, FRAMES, 48, 160, preset="train-tall", photos=False))


def test_the_leafy_presets_are_the_tall_presets_streams_and_streets() -> None:
    for leafy, tall in (("train-leafy", "train-tall"), ("heldout-leafy", "heldout-tall")):
        assert leafy in PRESET_NAMES and PRESETS[leafy].leafy_gardens and not PRESETS[tall].leafy_gardens
        assert PRESETS[leafy].stream == PRESETS[tall].stream
        assert [drive_layout(0, k, FRAMES, leafy) for k in range(30)] == [
            drive_layout(0, k, FRAMES, tall) for k in range(30)]


def test_a_residential_street_that_is_not_close_gets_tall_hedges_and_garden_walls(pair) -> None:
    leafy, tall = pair
    hedge_l, hedge_t = leafy.scene.kind == HEDGE, tall.scene.kind == HEDGE
    assert hedge_l.sum() == hedge_t.sum() >= 4
    ground = leafy.scene.ground_y
    raised = ground - leafy.scene.y_top[hedge_l]  # metres
    assert raised.min() >= TALL_HEDGE_HEIGHT_M[0] * 0.94 - 1e-6 and np.median(raised) > CAMERA_HEIGHT_M
    assert np.all(raised > ground - tall.scene.y_top[hedge_t])
    old_walls = {c.tobytes() for c in tall.scene.corners[tall.scene.kind == WALL]}  # the road's barrier walls
    garden = np.array([k == WALL and c.tobytes() not in old_walls
                       for k, c in zip(leafy.scene.kind, leafy.scene.corners)])
    assert garden.sum() >= 2 and (leafy.scene.kind == WALL).sum() == garden.sum() + len(old_walls)
    heights = ground - leafy.scene.y_top[garden]
    assert heights.min() >= GARDEN_WALL_HEIGHT_M[0] - 1e-6 and heights.max() <= GARDEN_WALL_HEIGHT_M[1] + 1e-6
    np.testing.assert_array_equal(leafy.trajectory.poses, tall.trajectory.poses)
    assert not np.array_equal(leafy.render(5).left, tall.render(5).left)


def test_the_other_prisms_of_a_residential_street_stay_where_they_were(pair) -> None:
    leafy, tall = pair
    keep_l = (leafy.scene.kind != HEDGE) & (leafy.scene.kind != WALL)
    keep_t = (tall.scene.kind != HEDGE) & (tall.scene.kind != WALL)
    np.testing.assert_array_equal(leafy.scene.corners[keep_l], tall.scene.corners[keep_t])
    np.testing.assert_array_equal(leafy.scene.y_top[keep_l], tall.scene.y_top[keep_t])


def test_a_street_that_is_not_residential_is_the_tall_presets_drive_pixel_for_pixel() -> None:
    assert_same_drive("heldout-leafy", "heldout-tall", _first_drive("heldout-leafy", False))
