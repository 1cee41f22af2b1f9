"""runtime/writers.py: the colour view of a disparity map and the per-image outputs of --save."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import pytest

from undemon.camera import Camera
from undemon.errors import BadInputError
from undemon.runtime.depth import depth_from_disparity
from undemon.runtime.writers import DEFAULT_SAVE, colorize_disparity, output_names, parse_save, write_depth_outputs


def _ramp(h: int, w: int) -> np.ndarray:
    """Disparity (px) rising from left to right, 1..50."""
    return np.tile(np.linspace(1.0, 50.0, w, dtype=np.float32), (h, 1))


def _brightness(bgr: np.ndarray) -> np.ndarray:
    return cv2.cvtColor(bgr, cv2.COLOR_BGR2GRAY).astype(np.float64)


@pytest.mark.parametrize("shape", [(40, 90), (375, 1242)])  # coloured directly / on a strided copy
def test_colour_view_is_full_size_and_brighter_where_nearer(shape: tuple[int, int]) -> None:
    colour = colorize_disparity(_ramp(*shape))
    assert colour.shape == (*shape, 3) and colour.dtype == np.uint8
    columns = _brightness(colour).mean(axis=0)
    assert columns[-1] > columns[len(columns) // 2] > columns[0]  # magma: dark far, bright near
    assert np.all(np.diff(columns[: int(0.95 * len(columns))]) >= -1.0)  # monotone up to the 99th percentile


def test_strided_colouring_matches_colouring_every_pixel() -> None:
    """The big-map shortcut (colour a strided copy, resize back) draws the same picture."""
    rng = np.random.default_rng(0)
    smooth = cv2.GaussianBlur(rng.uniform(1, 60, (375, 1242)).astype(np.float32), (0, 0), 12)
    quick = colorize_disparity(smooth).astype(np.int32)
    lo, hi = float(smooth.min()), float(np.percentile(smooth, 99))
    norm = np.clip(np.rint((smooth - lo) * 255.0 / (hi - lo)), 0, 255).astype(np.uint8)
    exact = cv2.applyColorMap(norm, cv2.COLORMAP_MAGMA).astype(np.int32)
    assert np.median(np.abs(quick - exact)) <= 2 and np.percentile(np.abs(quick - exact), 99) <= 12


@pytest.mark.parametrize("shape", [(40, 90), (375, 1242)])
def test_invalid_pixels_are_black_and_do_not_move_the_scale(shape: tuple[int, int]) -> None:
    disp = _ramp(*shape)
    holes = disp.copy()
    holes[5:9, 10:30] = np.nan
    holes[-3:, :4] = np.inf
    holes[21, 33] = np.nan  # odd row and column: a strided copy does not see it
    colour, reference = colorize_disparity(holes), colorize_disparity(disp)
    assert (colour[5:9, 10:30] == 0).all() and (colour[-3:, :4] == 0).all() and (colour[21, 33] == 0).all()
    valid = np.isfinite(holes)
    valid[4:10, 9:31] = valid[-4:, :5] = valid[20:23, 32:35] = False  # resizing spreads a hole by a pixel
    assert np.abs(colour[valid].astype(int) - reference[valid]).max() <= 3
    assert (colorize_disparity(np.full(shape, np.nan, np.float32)) == 0).all()  # nothing valid: all black


def test_default_outputs_and_their_files(tmp_path: Path) -> None:
    assert parse_save(None) == DEFAULT_SAVE == ("npy", "color")
    assert parse_save("color, depth16,NPY") == ("npy", "depth16", "color")
    with pytest.raises(BadInputError, match="unknown output tiff"):
        parse_save("npy,tiff")
    camera = Camera(500.0, 500.0, 60.0, 20.0, 120, 40)
    disp = np.full((40, 120), 0.1, np.float32)
    disp[0, 0] = np.nan
    result = depth_from_disparity(disp, camera, 0.5)
    assert result.n_invalid == 1 == result.invalid_count
    paths = write_depth_outputs(tmp_path, "f", result, None, ("npy", "depth16", "color"))
    assert [p.name for p in paths] == output_names("f", ("npy", "depth16", "color"))
    depth = np.load(tmp_path / "f_depth.npy")
    np.testing.assert_array_equal(depth, result.depth_m)
    assert np.isnan(depth[0, 0]) and depth[1, 1] == pytest.approx(500.0 * 0.5 / 12.0)
    png = cv2.imread(str(tmp_path / "f_depth.png"), cv2.IMREAD_UNCHANGED)
    assert png.dtype == np.uint16 and png[0, 0] == 0 and png[1, 1] == round(256 * 500.0 * 0.5 / 12.0)
    jpg = cv2.imread(str(tmp_path / "f_disp.jpg"))
    assert jpg.shape == (40, 120, 3)
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(p.name for p in paths)  # no temp files left
