"""The geometric step's translation given its rotation (``translation_given_rotation``): exact on exact
points, and the scale taken from the corners below the optical axis when those above it are asked to
count less, unless too few lie below; the option of the mean of both frames' readings."""

from __future__ import annotations

import numpy as np

from undemon.runtime.geometric import GeometricSettings, translation_given_rotation, with_both_frames_scale
from undemon.runtime.transforms import euler_to_matrix

K = np.array([[700.0, 0.0, 600.0], [0.0, 700.0, 180.0], [0.0, 0.0, 1.0]])
R = euler_to_matrix(np.radians([0.2, 1.0, 0.1]))
T_TRUE = np.array([0.05, -0.02, 1.0])  # m


def _scene(n_below: int, n_above: int, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """Points [N, 3] in camera t (m; y down: the first ``n_below`` below the optical axis) and their
    pixels [N, 2] in frame t+1 under (R, T_TRUE)."""
    rng = np.random.default_rng(seed)
    below = rng.uniform([-6, 0.3, 5], [6, 1.6, 40], (n_below, 3))
    above = rng.uniform([-6, -6, 4], [6, -0.3, 15], (n_above, 3))  # a wall or tree line near the road
    obj = np.concatenate([below, above])
    return obj, _pixels(obj @ R.T + T_TRUE)


def _pixels(points: np.ndarray) -> np.ndarray:
    """Pixels [N, 2] of camera points [N, 3] (m) under ``K``."""
    return points[:, :2] / points[:, 2:] * K[[0, 1], [0, 1]] + K[[0, 1], [2, 2]]


def _read_far_above(obj: np.ndarray, n_below: int, factor: float) -> np.ndarray:
    """The same points with those above the axis read ``factor`` times too far (along their rays)."""
    out = obj.copy()
    out[n_below:] *= factor
    return out


def test_exact_points_give_the_translation_with_either_weight() -> None:
    obj, img = _scene(40, 60)
    for weight in (1.0, 0.3, 0.0):
        t = translation_given_rotation(obj, img, K, R, 2.0, weight, 10)
        np.testing.assert_allclose(t, T_TRUE, atol=1e-9)


def test_points_above_the_axis_read_too_far_do_not_move_the_scale_at_weight_0() -> None:
    obj, img = _scene(40, 60)
    wrong = _read_far_above(obj, 40, 1.5)
    t_all = translation_given_rotation(wrong, img, K, R, 2.0, 1.0, 10)
    t_below = translation_given_rotation(wrong, img, K, R, 2.0, 0.0, 10)
    assert np.linalg.norm(t_all) > 1.1 * np.linalg.norm(T_TRUE)  # the far reading lengthens the step
    np.testing.assert_allclose(t_below, T_TRUE, atol=1e-9)


def test_too_few_points_below_the_axis_keep_every_point() -> None:
    obj, img = _scene(5, 60)
    wrong = _read_far_above(obj, 5, 1.5)
    np.testing.assert_array_equal(translation_given_rotation(wrong, img, K, R, 2.0, 0.0, 10),
                                  translation_given_rotation(wrong, img, K, R, 2.0, 1.0, 10))


def test_both_frames_scale_is_the_mean_of_the_two_frames_readings() -> None:
    """Frame t+1's depths read 1.2x too far lengthen its reading of the step by 1.2: the mean is 1.1x."""
    obj, img1 = _scene(60, 40)
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = R, T_TRUE
    p0 = _pixels(obj)
    z1 = (obj @ R.T + T_TRUE)[:, 2]
    settings = GeometricSettings(above_axis_weight=1.0)
    exact = with_both_frames_scale(T, p0, img1, z1, K, settings, 1.0, 0.54)
    np.testing.assert_allclose(exact, T, atol=1e-9)
    far = with_both_frames_scale(T, p0, img1, 1.2 * z1, K, settings, 1.0, 0.54)
    np.testing.assert_allclose(far[:3, :3], R)
    assert abs(np.linalg.norm(far[:3, 3]) / np.linalg.norm(T_TRUE) - 1.1) < 0.02
