"""undemon.disparity: the one disparity <-> depth conversion and its invalid-pixel convention,
and the callers that must agree with it."""

from __future__ import annotations

import numpy as np
import pytest

from undemon.camera import Camera
from undemon.disparity import (
    depth_from_disparity_fraction,
    depth_from_disparity_px,
    disparity_px_from_depth,
    invalid_mask,
)


def test_depth_is_fx_times_baseline_over_disparity_and_nan_where_invalid() -> None:
    disp_px = np.array([[10.0, 0.0, -3.0], [np.nan, np.inf, 72.0]], np.float32)
    depth = depth_from_disparity_px(disp_px, 720.0, 0.54)
    assert depth.dtype == np.float32 and depth.shape == (2, 3)
    assert depth[0, 0] == pytest.approx(720 * 0.54 / 10) and depth[1, 2] == pytest.approx(5.4)
    assert np.isnan(depth[[0, 0, 1, 1], [1, 2, 0, 1]]).all()  # 0, negative, NaN, inf: no depth
    assert (invalid_mask(disp_px) == np.isnan(depth)).all()


def test_fraction_of_width_and_the_inverse() -> None:
    d = np.array([0.01, 0.1, 0.3], np.float32)
    depth = depth_from_disparity_fraction(d, 707.0, 0.54, 1242)
    assert np.allclose(depth, 707.0 * 0.54 / (d * 1242), rtol=1e-6)
    assert np.allclose(disparity_px_from_depth(depth, 707.0, 0.54), d * 1242, rtol=1e-5)
    assert np.isnan(disparity_px_from_depth(np.array([0.0, np.nan], np.float32), 707.0, 0.54)).all()


def test_runtime_and_evaluation_use_the_same_conversion() -> None:
    """The runtime's DepthResult, the evaluation's disparity_to_depth and the core agree pixel for pixel."""
    from undemon.eval.depth_data import DepthSample, disparity_to_depth
    from undemon.runtime.depth import depth_from_disparity

    rng = np.random.default_rng(0)
    d = rng.uniform(-0.01, 0.3, (12, 40)).astype(np.float32)
    d[0, 0] = np.nan
    cam = Camera(30.0, 30.0, 20.0, 6.0, 40, 12)
    runtime = depth_from_disparity(d, cam, 0.5).depth_m
    sample = DepthSample("x", np.zeros((12, 40), np.float32), 30.0, 0.5, None)
    evaluation, _ = disparity_to_depth(d, sample)
    core = depth_from_disparity_fraction(d, 30.0, 0.5, 40)
    np.testing.assert_array_equal(runtime, core)
    np.testing.assert_array_equal(evaluation, core)
    assert np.isnan(core[d <= 0]).all() and np.isnan(core[0, 0])


def test_disparity_and_depth_share_their_invalid_pixels_and_count_them() -> None:
    from undemon.disparity import disparity_and_depth

    d = np.array([[0.01, 0.0, -0.2, np.nan], [np.inf, 1e-44, 0.3, -np.inf]], np.float32)
    disp_px, depth, invalid = disparity_and_depth(d, 1242, 720.0, 0.54)
    assert disp_px.dtype == depth.dtype == np.float32 and depth.shape == d.shape
    # 0, negative, NaN, +inf, -inf, and 1e-44 * 1242 px whose depth overflows float32: no depth
    bad = np.array([[False, True, True, True], [True, True, False, True]])
    assert invalid == bad.sum() == 6
    assert (np.isnan(depth) == bad).all() and (np.isnan(disp_px) == bad).all()
    np.testing.assert_allclose(disp_px[~bad], d[~bad] * 1242, rtol=1e-6)
    np.testing.assert_allclose(depth[~bad], 720.0 * 0.54 / (d[~bad] * 1242), rtol=1e-6)
    clean = np.full((3, 5), 0.05, np.float32)
    assert disparity_and_depth(clean, 100, 50.0, 0.5)[2] == 0
    # the same numbers as the public one-step conversion
    np.testing.assert_array_equal(depth, depth_from_disparity_fraction(d, 720.0, 0.54, 1242))


def test_a_non_positive_scale_takes_the_general_path() -> None:
    v = np.array([2.0, 0.0, np.nan, -4.0], np.float32)
    out = depth_from_disparity_px(v, -10.0, 1.0)  # not a camera anyone has, but defined: -10 / v
    assert out[0] == pytest.approx(-5.0)  # the value itself
    assert np.isnan(out[1:]).all()  # 0, NaN and negative inputs stay invalid whatever the scale
