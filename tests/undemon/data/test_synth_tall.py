"""The ``*-tall`` presets: the close presets with the hedges of a close street raised above the
camera; everything else the close preset's drive, pixel for pixel."""

from __future__ import annotations

import numpy as np
import pytest
from synth_drives import assert_same_drive

from undemon.cli.synth import PRESET_NAMES
from undemon.data.synth import make_sequence
from undemon.data.synth.presets import PRESETS
from undemon.data.synth.props import HEDGE_HEIGHT_M, TALL_HEDGE_HEIGHT_M
from undemon.data.synth.rig import CAMERA_HEIGHT_M
from undemon.data.synth.scene import HEDGE
from undemon.data.synth.sequence import drive_layout

FRAMES = 30


def _first_drive(preset: str, close: bool) -> int:
    return next(k for k in range(20) if drive_layout(0, k, FRAMES, preset).close_frontage == close)


@pytest.fixture(scope="module")
def pair() -> tuple:
    """The first close drive of train-tall (seed 0) and the same drive under train-close."""
    k = _first_drive("train-tall", True)
    return (make_sequence(0, k, FRAMES, 48, 160, preset="train-tall", photos=False),
            make_sequence(0, k, FRAMES, 48, 160, preset="train-close", photos=False))


def test_the_tall_presets_are_the_close_presets_streams_and_streets() -> None:
    for tall, close in (("train-tall", "train-close"), ("heldout-tall", "heldout-close")):
        assert tall in PRESET_NAMES and PRESETS[tall].tall_hedges and not PRESETS[close].tall_hedges
        assert PRESETS[tall].stream == PRESETS[close].stream
        assert PRESETS[tall].close_frontage_probability == PRESETS[close].close_frontage_probability
        assert [drive_layout(0, k, FRAMES, tall) for k in range(30)] == [
            drive_layout(0, k, FRAMES, close) for k in range(30)]


def test_a_close_street_keeps_every_prism_but_raises_its_hedges_above_the_camera(pair) -> None:
    tall, close = pair
    np.testing.assert_array_equal(tall.scene.corners, close.scene.corners)
    np.testing.assert_array_equal(tall.trajectory.poses, close.trajectory.poses)
    hedge = tall.scene.kind == HEDGE
    assert hedge.sum() >= 4
    np.testing.assert_array_equal(tall.scene.y_top[~hedge], close.scene.y_top[~hedge])
    ground = tall.scene.ground_y
    raised, low = ground - tall.scene.y_top[hedge], ground - close.scene.y_top[hedge]  # heights, metres
    assert low.min() >= HEDGE_HEIGHT_M[0] * 0.94 - 1e-6 and low.max() <= HEDGE_HEIGHT_M[1] * 1.06 + 1e-6
    assert raised.min() >= TALL_HEDGE_HEIGHT_M[0] * 0.94 - 1e-6 and raised.max() <= TALL_HEDGE_HEIGHT_M[1] * 1.06 + 1e-6
    assert np.all(raised > low) and np.median(raised) > CAMERA_HEIGHT_M
    assert not np.array_equal(tall.render(5).left, close.render(5).left)


def test_a_street_that_is_not_close_is_the_close_presets_drive_pixel_for_pixel() -> None:
    assert_same_drive("heldout-tall", "heldout-close", _first_drive("heldout-tall", False))
