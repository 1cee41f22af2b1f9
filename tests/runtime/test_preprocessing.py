"""Images of any layout, dtype and size -> the network convention (RGB float32 NCHW in [0, 1])."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import pytest

from undemon.errors import BadInputError
from undemon.runtime.image import read_image, resize, to_network_input, to_rgb, to_rgb8


def _rgb(h: int = 40, w: int = 60) -> np.ndarray:
    rng = np.random.default_rng(0)
    return rng.integers(0, 256, (h, w, 3), dtype=np.uint8)


def test_layouts_and_dtypes_agree() -> None:
    rgb = _rgb()
    ref = to_network_input(rgb, 32, 64)
    assert ref.shape == (1, 3, 32, 64) and ref.dtype == np.float32 and 0 <= ref.min() and ref.max() <= 1
    np.testing.assert_array_equal(to_network_input(rgb[:, :, ::-1], 32, 64, order="bgr"), ref)
    rgba = np.concatenate([rgb, np.full(rgb.shape[:2] + (1,), 7, np.uint8)], axis=2)
    np.testing.assert_array_equal(to_network_input(rgba, 32, 64), ref)  # alpha dropped
    # the same intensities in 16 bits and as floats (resizing runs in the input's dtype, for speed
    # and memory, so uint8 results are rounded to whole levels: within one level of 1/255)
    as16 = rgb.astype(np.uint16) * 257
    as_float = rgb.astype(np.float32) / 255
    np.testing.assert_allclose(to_network_input(as16, 32, 64), to_network_input(as_float, 32, 64), atol=1e-5)
    np.testing.assert_allclose(to_network_input(as_float, 32, 64), ref, atol=1 / 255)
    np.testing.assert_allclose(to_network_input(as_float, 40, 60), rgb.transpose(2, 0, 1)[None] / 255, atol=1e-6)
    gray = rgb[:, :, 1]
    g = to_network_input(gray, 32, 64)
    np.testing.assert_array_equal(g[0, 0], g[0, 2])  # gray replicated to 3 channels
    np.testing.assert_array_equal(to_network_input(gray[:, :, None], 32, 64), g)


def test_channel_order_really_matters() -> None:
    img = np.zeros((8, 8, 3), np.uint8)
    img[..., 0] = 255  # red in RGB
    x = to_network_input(img, 8, 8)
    assert x[0, 0].min() == 1.0 and x[0, 2].max() == 0.0
    y = to_network_input(img, 8, 8, order="bgr")  # the same array read as BGR: blue
    assert y[0, 2].min() == 1.0 and y[0, 0].max() == 0.0


def test_resize_area_down_linear_up() -> None:
    img = np.zeros((4, 4), np.float32)
    img[::2, ::2] = 1.0
    assert resize(img, 2, 2).tolist() == [[0.25, 0.25], [0.25, 0.25]]  # area average
    up = resize(np.array([[0.0, 1.0]], np.float32), 4, 1)
    assert up[0, 0] == 0.0 and up[0, -1] == 1.0 and 0 < up[0, 1] < up[0, 2] < 1  # bilinear ramp
    tiny = to_network_input(np.full((1, 2, 3), 128, np.uint8), 128, 256)  # the smallest image it takes
    assert tiny.shape == (1, 3, 128, 256) and np.allclose(tiny, 128 / 255)


def test_bad_arrays_are_refused() -> None:
    with pytest.raises(BadInputError, match="channels"):
        to_rgb(np.zeros((4, 4, 2), np.uint8))
    with pytest.raises(BadInputError, match="dtype"):
        to_rgb(np.zeros((4, 4), np.int32))
    with pytest.raises(BadInputError, match="shape"):
        to_rgb(np.zeros((0, 4, 3), np.uint8))
    with pytest.raises(BadInputError, match="NaN"):
        to_network_input(np.full((4, 4, 3), np.nan, np.float32), 4, 4)


def test_read_image_files(tmp_path: Path) -> None:
    rgb = _rgb()
    cv2.imwrite(str(tmp_path / "c.png"), rgb[:, :, ::-1])
    np.testing.assert_array_equal(read_image(tmp_path / "c.png"), rgb)  # RGB out
    cv2.imwrite(str(tmp_path / "g16.png"), (rgb[:, :, 0].astype(np.uint16) * 257))
    g16 = read_image(tmp_path / "g16.png")
    assert g16.dtype == np.uint16 and g16.ndim == 2
    assert to_rgb8(g16).dtype == np.uint8 and to_rgb8(g16).shape == rgb.shape
    rgba = np.dstack([rgb[:, :, ::-1], np.full(rgb.shape[:2], 9, np.uint8)])
    cv2.imwrite(str(tmp_path / "a.png"), rgba)
    np.testing.assert_array_equal(read_image(tmp_path / "a.png"), rgb)
    (tmp_path / "empty.png").write_bytes(b"")
    with pytest.raises(BadInputError, match="empty.png: image file is empty"):
        read_image(tmp_path / "empty.png")
    (tmp_path / "text.png").write_text("not an image")
    with pytest.raises(BadInputError, match="text.png: not a readable image"):
        read_image(tmp_path / "text.png")
    with pytest.raises(BadInputError, match="missing.png: image not found"):
        read_image(tmp_path / "missing.png")
