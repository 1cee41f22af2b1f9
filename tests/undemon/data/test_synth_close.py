"""The ``*-close`` presets: half the residential streets with houses and garden trees close to the
sidewalk; every other street the same drive as the base preset's, pixel for pixel."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from synth_drives import assert_same_drive

from undemon.cli.synth import PRESET_NAMES
from undemon.data.synth import make_sequence
from undemon.data.synth.presets import PRESETS
from undemon.data.synth.scene import BUILDING, CROWN, TRUNK
from undemon.data.synth.sequence import drive_layout

FRAMES = 30


def _close_flags(preset: str, drives: int) -> tuple[list[bool], list[bool]]:
    layouts = [drive_layout(0, k, FRAMES, preset) for k in range(drives)]
    return [r.residential for r in layouts], [r.close_frontage for r in layouts]


@pytest.fixture(scope="module")
def pair() -> tuple:
    """The first close drive of train-close (seed 0) and the same drive under train."""
    k = next(k for k in range(20) if drive_layout(0, k, FRAMES, "train-close").close_frontage)
    return (make_sequence(0, k, FRAMES, 48, 160, preset="train-close", photos=False),
            make_sequence(0, k, FRAMES, 48, 160, preset="train", photos=False))


def test_half_the_residential_streets_are_close_and_only_in_the_close_presets() -> None:
    residential, close = _close_flags("train-close", 80)
    assert not any(c and not r for r, c in zip(residential, close))  # only residential streets are close
    share = sum(close) / sum(residential)
    assert 0.3 < share < 0.7
    for base in ("train", "heldout", "heldout-wide"):
        assert PRESETS[base].close_frontage_probability == 0.0
        assert not any(_close_flags(base, 40)[1])
    assert PRESETS["train-close"].stream == PRESETS["train"].stream
    assert PRESETS["heldout-close"].stream == PRESETS["heldout"].stream


def test_a_street_that_is_not_close_is_the_base_presets_drive_pixel_for_pixel() -> None:
    k = next(k for k in range(20) if not drive_layout(0, k, 3, "heldout-close").close_frontage)
    close, _ = assert_same_drive("heldout-close", "heldout", k)
    assert not close.scene.road.close_frontage


def _house_fronts(seq, side: float) -> np.ndarray:
    """|v| (metres from the street's centre line) of the nearest corner of each house piece on ``side`` (+1 right)."""
    corners = seq.scene.corners[seq.scene.kind == BUILDING]
    _, v = seq.scene.uv.lookup(corners[..., 0], corners[..., 1])
    return np.abs(v).min(axis=1)[np.sign(v.mean(axis=1)) == side]


def test_a_close_street_keeps_its_drive_with_nearer_houses_and_more_garden_trees(pair) -> None:
    close, base = pair
    np.testing.assert_array_equal(close.trajectory.poses, base.trajectory.poses)  # the same drive
    assert close.scene.road == dataclasses.replace(base.scene.road, close_frontage=True)
    for side in (1.0, -1.0):  # the farthest fronts (90th percentile): 6.45 m behind the edge, or 3.33 m
        assert np.percentile(_house_fronts(close, side), 90) < np.percentile(_house_fronts(base, side), 90) - 1.5
    assert (close.scene.kind == CROWN).sum() > 1.3 * (base.scene.kind == CROWN).sum()


def test_garden_trees_of_a_close_street_stand_in_front_of_the_facades(pair) -> None:
    close, _ = pair
    scene = close.scene
    trunks = scene.corners[scene.kind == TRUNK].mean(axis=1)  # [T, 2] centres
    houses = scene.corners[scene.kind == BUILDING]            # [B, 4, 2] convex footprints
    edges = np.roll(houses, -1, axis=1) - houses
    rel = trunks[:, None, None, :] - houses[None]             # [T, B, 4, 2]
    cross = edges[None, ..., 0] * rel[..., 1] - edges[None, ..., 1] * rel[..., 0]
    inside = (cross > 0).all(axis=2) | (cross < 0).all(axis=2)
    assert len(trunks) > 10 and not inside.any()


def test_a_close_street_shows_nearer_things_above_the_horizon(pair) -> None:
    """Rows just above the horizon (what the parked cars do not cover): nearer on the close street."""
    close, base = pair
    rows = slice(14, 22)  # of 48; the horizon is near row 24

    def band(seq) -> float:
        depth = np.concatenate([seq.render(i).depth[rows].ravel() for i in (0, 10, 20)])
        return float(np.median(np.where(np.isfinite(depth), depth, 1e3)))

    assert band(close) < 0.85 * band(base)


def test_the_cli_offers_every_preset() -> None:
    assert PRESET_NAMES == list(PRESETS)
