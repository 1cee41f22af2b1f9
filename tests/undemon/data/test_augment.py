"""augment_snippet: the flip mirrors the principal point about the pixel-centre span [0, W-1], or
keeps it within half a pixel (``flip_about="principal-point"``)."""

from __future__ import annotations

import numpy as np
import pytest

from undemon.data.augment import augment_snippet


def _project(K: np.ndarray, X: np.ndarray) -> np.ndarray:
    """Pixel coordinates [N, 2] of camera points X [N, 3]."""
    p = (K @ X.T).T
    return p[:, :2] / p[:, 2:3]


def _flip_draws(flip: bool) -> np.random.Generator:
    """A generator whose first draws make augment_snippet flip (or not) and skip the photometric steps."""
    for seed in range(1000):
        draws = np.random.default_rng(seed).random(4) < 0.5
        if bool(draws[0]) == flip and not draws[1:].any():
            return np.random.default_rng(seed)
    raise AssertionError("no seed found")


def test_flip_mirrors_images_swaps_views_and_cx_about_pixel_centres() -> None:
    n, H, W = 3, 8, 20
    rng = np.random.default_rng(0)
    left = rng.random((n, 3, H, W), dtype=np.float32)
    right = rng.random((n, 3, H, W), dtype=np.float32)
    K = np.array([[15.0, 0, 9.3], [0, 15.0, 3.6], [0, 0, 1]], np.float32)
    out_l, out_r, K_f = augment_snippet(left, right, K, _flip_draws(True))
    np.testing.assert_array_equal(out_l, right[..., ::-1])
    np.testing.assert_array_equal(out_r, left[..., ::-1])
    assert K_f[0, 2] == np.float32(W - 1 - 9.3)
    assert K[0, 2] == np.float32(9.3)  # input untouched
    # The mirrored scene (X -> -X) projects where the pixel went: column u -> W - 1 - u.
    X = np.array([[1.0, 0.5, 4.0], [-2.0, 0.1, 7.0], [0.3, -0.2, 2.5]])
    u = _project(K.astype(np.float64), X)
    u_mirror = _project(K_f.astype(np.float64), X * [-1, 1, 1])
    np.testing.assert_allclose(u_mirror[:, 0], W - 1 - u[:, 0], atol=1e-5)
    np.testing.assert_allclose(u_mirror[:, 1], u[:, 1], atol=1e-5)


def test_flip_about_the_principal_point_keeps_cx_and_the_camera_model() -> None:
    n, H, W = 2, 6, 20
    rng = np.random.default_rng(2)
    left = rng.random((n, 3, H, W), dtype=np.float32)
    right = rng.random((n, 3, H, W), dtype=np.float32)
    K = np.array([[15.0, 0, 7.8], [0, 15.0, 3.0], [0, 0, 1]], np.float32)  # cx 1.7 px left of the centre 9.5
    out_l, out_r, K_f = augment_snippet(left, right, K, _flip_draws(True), flip_about="principal-point")
    axis = 16  # round(2 cx)
    assert K_f[0, 2] == np.float32(axis - 7.8) and abs(K_f[0, 2] - K[0, 2]) <= 0.5
    for x in range(W):  # pixel x shows column 16 - x of the other view; columns past the edge repeat it
        source = min(max(axis - x, 0), W - 1)
        np.testing.assert_array_equal(out_l[..., x], right[..., source])
        np.testing.assert_array_equal(out_r[..., x], left[..., source])
    # Inside the image, the mirrored scene projects where the pixel went: column u -> 16 - u.
    X = np.array([[0.2, 0.5, 4.0], [-0.5, 0.1, 7.0], [0.1, -0.2, 2.5]])
    u = _project(K.astype(np.float64), X)
    u_mirror = _project(K_f.astype(np.float64), X * [-1, 1, 1])
    np.testing.assert_allclose(u_mirror[:, 0], axis - u[:, 0], atol=1e-5)
    # A centred principal point flips exactly as the centre flip does.
    K_c = K.copy()
    K_c[0, 2] = (W - 1) / 2
    centre = augment_snippet(left, right, K_c, _flip_draws(True))
    principal = augment_snippet(left, right, K_c, _flip_draws(True), flip_about="principal-point")
    for a, b in zip(centre, principal):
        np.testing.assert_array_equal(a, b)


def test_no_flip_keeps_camera_and_views() -> None:
    rng = np.random.default_rng(1)
    left = rng.random((2, 3, 4, 6), dtype=np.float32)
    right = rng.random((2, 3, 4, 6), dtype=np.float32)
    K = np.eye(3, dtype=np.float32)
    out_l, out_r, K_out = augment_snippet(left, right, K, _flip_draws(False))
    np.testing.assert_array_equal(out_l, left)
    np.testing.assert_array_equal(out_r, right)
    np.testing.assert_array_equal(K_out, K)


@pytest.mark.parametrize("wide", [False, True])
def test_photometric_changes_are_the_same_for_every_image_and_stay_in_range(wide: bool) -> None:
    rng = np.random.default_rng(2)
    base = rng.random((1, 3, 4, 6), dtype=np.float32) * 0.4 + 0.1
    left = np.repeat(base, 3, axis=0)
    for seed in range(40):
        out_l, out_r, _ = augment_snippet(left, left.copy(), np.eye(3, dtype=np.float32),
                                          np.random.default_rng(seed), wide=wide)
        assert out_l.min() >= 0.0 and out_l.max() <= 1.0
        for i in range(1, 3):  # every frame of the snippet gets the same change
            np.testing.assert_array_equal(out_l[i], out_l[0])
        np.testing.assert_array_equal(out_l, out_r)  # and both views of the rig


def test_wide_keeps_the_papers_draws_and_adds_contrast_and_saturation() -> None:
    rng = np.random.default_rng(3)
    left = rng.random((3, 3, 8, 10), dtype=np.float32) * 0.6 + 0.2
    right = rng.random((3, 3, 8, 10), dtype=np.float32) * 0.6 + 0.2
    K = np.eye(3, dtype=np.float32)
    changed = 0
    for seed in range(40):
        paper = augment_snippet(left, right, K, np.random.default_rng(seed))
        # The paper's changes use the first draws, so a paper run replays the same with or without wide.
        draws = np.random.default_rng(seed)
        draws.random(4), draws.uniform(), draws.uniform(), draws.uniform(size=3)
        contrast, saturation = draws.random(2) < 0.5
        c, s = draws.uniform(0.5, 1.6), draws.uniform(0.4, 1.6)
        wide_l, wide_r, K_w = augment_snippet(left, right, K, np.random.default_rng(seed), wide=True)
        np.testing.assert_array_equal(K_w, paper[2])
        expected = []
        for x in paper[:2]:
            expected.append(x.astype(np.float64))
        grey = np.array([0.299, 0.587, 0.114])
        if contrast:
            pivot = np.mean([np.einsum("c,nchw->nhw", grey, x).mean() for x in expected])
            expected = [np.clip(pivot + c * (x - pivot), 0, 1) for x in expected]
        if saturation:
            expected = [np.clip(g + s * (x - g), 0, 1) for x in expected
                        for g in [np.einsum("c,nchw->nhw", grey, x)[:, None]]]
        np.testing.assert_allclose(wide_l, expected[0], atol=1e-5)
        np.testing.assert_allclose(wide_r, expected[1], atol=1e-5)
        assert wide_l.dtype == np.float32 and wide_l.min() >= 0 and wide_l.max() <= 1
        changed += bool(contrast or saturation)
    assert 20 < changed < 40  # each change has p = 0.5


def test_saturation_zero_end_is_grey() -> None:
    from undemon.data.augment import _saturate

    x = np.random.default_rng(5).random((1, 3, 4, 4), dtype=np.float32)
    grey = _saturate(x, np.float32(0.0))
    np.testing.assert_allclose(grey[:, 0], grey[:, 1], atol=1e-6)
    np.testing.assert_allclose(grey[:, 0], 0.299 * x[:, 0] + 0.587 * x[:, 1] + 0.114 * x[:, 2], atol=1e-6)


def _high_frequency_energy(images: np.ndarray) -> float:
    """Mean squared horizontal and vertical pixel differences of images [n, 3, H, W]."""
    return float(np.mean(np.diff(images, axis=-1) ** 2) + np.mean(np.diff(images, axis=-2) ** 2))


@pytest.mark.parametrize("wide", [False, True])
def test_sharpness_blurs_or_sharpens_every_image_alike_and_keeps_the_other_draws(wide: bool) -> None:
    rng = np.random.default_rng(6)
    base = rng.random((1, 3, 16, 24), dtype=np.float32) * 0.5 + 0.25
    left = np.repeat(base, 3, axis=0)
    K = np.eye(3, dtype=np.float32)
    seen = {"blur": 0, "sharpen": 0, "none": 0}
    for seed in range(60):
        plain_l, plain_r, plain_K = augment_snippet(left, left.copy(), K, np.random.default_rng(seed), wide=wide)
        out_l, out_r, K_s = augment_snippet(left, left.copy(), K, np.random.default_rng(seed), wide=wide,
                                            sharpness=True)
        np.testing.assert_array_equal(K_s, plain_K)  # the flip and the colours are those without it
        for i in range(1, 3):
            np.testing.assert_array_equal(out_l[i], out_l[0])
        np.testing.assert_array_equal(out_l, out_r)
        assert out_l.dtype == np.float32 and out_l.min() >= 0.0 and out_l.max() <= 1.0
        draws = np.random.default_rng(seed)  # replay: the paper's draws, the wide ones, then these
        draws.random(4), draws.uniform(), draws.uniform(), draws.uniform(size=3)
        if wide:
            draws.random(2), draws.uniform(), draws.uniform()
        change, blur = draws.random(2) < 0.5
        before, after = _high_frequency_energy(plain_l), _high_frequency_energy(out_l)
        if not change:
            np.testing.assert_array_equal(out_l, plain_l)
            seen["none"] += 1
        elif blur:
            assert after < 0.9 * before, (seed, before, after)
            assert abs(out_l.mean() - plain_l.mean()) < 0.01  # a blur keeps the mean level
            seen["blur"] += 1
        else:
            assert after > 1.2 * before, (seed, before, after)
            seen["sharpen"] += 1
    assert all(count >= 8 for count in seen.values()), seen  # p = 0.5, then blur or sharpen half each


def test_grey_turns_a_share_of_snippets_grey_and_keeps_the_other_draws() -> None:
    """Grey snippets are each image's grey level in all three channels, as the runtime runs a grey
    camera's frames (undemon.preprocess.to_rgb repeats a grey image's one channel); the rest are
    untouched."""
    from undemon.preprocess import to_rgb

    grey_frame = np.random.default_rng(1).random((4, 5), dtype=np.float32)
    assert np.array_equal(to_rgb(grey_frame), np.repeat(grey_frame[:, :, None], 3, axis=2))
    rng = np.random.default_rng(8)
    left = rng.random((3, 3, 12, 20), dtype=np.float32)
    K = np.eye(3, dtype=np.float32)
    greys = 0
    for seed in range(200):
        plain = augment_snippet(left, left[::-1].copy(), K, np.random.default_rng(seed), wide=True, sharpness=True)
        out = augment_snippet(left, left[::-1].copy(), K, np.random.default_rng(seed), wide=True, sharpness=True,
                              grey=0.3)
        np.testing.assert_array_equal(out[2], plain[2])
        if np.array_equal(out[0], plain[0]):
            np.testing.assert_array_equal(out[1], plain[1])
            continue
        greys += 1
        for got, colour in zip(out[:2], plain[:2]):
            want = np.einsum("c,nchw->nhw", np.array([0.299, 0.587, 0.114], np.float32), colour)
            for c in range(3):
                np.testing.assert_allclose(got[:, c], want, rtol=1e-6, atol=1e-6)
    assert 40 <= greys <= 80  # 30% of 200, within sampling noise
    # a share of 0 draws nothing: the same snippets as before the option existed
    a = augment_snippet(left, left.copy(), K, np.random.default_rng(3), wide=True)
    b = augment_snippet(left, left.copy(), K, np.random.default_rng(3), wide=True, grey=0.0)
    for x, y in zip(a, b):
        np.testing.assert_array_equal(x, y)
