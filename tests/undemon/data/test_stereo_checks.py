"""The rectification check of a stereo rig before training: the vertical offsets of matched features
fitted as a shift plus a slope across the image, so that a roll of the right camera, which moves one
side up and the other down, is refused at any frame size as well as a shift."""

from __future__ import annotations

import math
import re
import shutil
from pathlib import Path

import cv2
import numpy as np
import pytest

from undemon.data.plain_layout import plain_drives
from undemon.data.stereo_checks import MAX_VERTICAL_OFFSET_PX, check_rectified, fit_vertical_offsets
from undemon.errors import BadInputError

SIZES = [(256, 512), (128, 256)]  # (height, width)


@pytest.fixture(scope="module", params=SIZES, ids=lambda s: f"{s[0]}x{s[1]}")
def rig(request: pytest.FixtureRequest, tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The generator's plain stereo folder (undemon-synth DIR --layout plain --sequences 1 --frames 3):
    rectified left/right frames and their calib.yaml."""
    from undemon.data.synth import generate

    height, width = request.param
    out = tmp_path_factory.mktemp("stereo") / f"rig{width}"
    generate(out, layout="plain", sequences=1, frames=3, height=height, width=width, seed=3, photos=False)
    return out


def _warped(rig: Path, dst: Path, matrix: np.ndarray) -> Path:
    """A copy of ``rig`` whose right frames are warped by the 2x3 ``matrix``."""
    shutil.copytree(rig, dst)
    for f in sorted((dst / "right").glob("*.png")):
        image = cv2.imread(str(f))
        h, w = image.shape[:2]
        cv2.imwrite(str(f), cv2.warpAffine(image, matrix, (w, h), borderMode=cv2.BORDER_REFLECT))
    return dst


def _size(rig: Path) -> tuple[int, int]:
    h, w = cv2.imread(str(sorted((rig / "left").glob("*.png"))[0])).shape[:2]
    return h, w


def _rolled(rig: Path, dst: Path, degrees: float) -> Path:
    h, w = _size(rig)
    return _warped(rig, dst, cv2.getRotationMatrix2D(((w - 1) / 2, (h - 1) / 2), degrees, 1.0))


def test_the_unrolled_rig_passes(rig: Path) -> None:
    found = check_rectified(plain_drives(rig)[0])
    assert abs(found.fit.shift_px) < 0.2 and found.edge_offset_px < 0.2 and abs(found.fit.roll_deg) < 0.05
    assert found.disparity_px > 1.0 and found.fit.inliers > 100


@pytest.mark.parametrize("degrees", [1.0, -1.0])
def test_a_right_camera_rolled_by_one_degree_is_refused_naming_the_angle(rig: Path, tmp_path: Path,
                                                                          degrees: float) -> None:
    _, width = _size(rig)
    rolled = _rolled(rig, tmp_path / "rolled", degrees)
    with pytest.raises(BadInputError) as err:
        check_rectified(plain_drives(rolled)[0])
    message = str(err.value)
    assert "\n" not in message and "rolled: left and right frames are not rectified" in message
    angle = re.search(r"the right frame is rolled by ([0-9.]+) degrees against the left \(([0-9.]+) px apart "
                      rf"vertically at the edges of {width} px\)", message)
    assert angle is not None, message
    assert float(angle.group(1)) == pytest.approx(1.0, abs=0.1)
    assert float(angle.group(2)) == pytest.approx(width / 2 * math.tan(math.radians(1.0)), rel=0.1)
    assert "at the image's centre" not in message  # a roll about the centre: no shift


def test_the_rule_is_the_offset_at_the_edges_not_the_angle(rig: Path, tmp_path: Path) -> None:
    """0.3 degrees moves the edges of 512 px by 1.34 px (refused) and of 256 px by 0.67 px (passes)."""
    _, width = _size(rig)
    rolled = _rolled(rig, tmp_path / "rolled", 0.3)
    edge = width / 2 * math.tan(math.radians(0.3))
    if edge > MAX_VERTICAL_OFFSET_PX:
        with pytest.raises(BadInputError, match=r"rolled by 0\.[23]\d degrees"):
            check_rectified(plain_drives(rolled)[0])
    else:
        found = check_rectified(plain_drives(rolled)[0])
        assert found.fit.roll_deg == pytest.approx(0.3, abs=0.05)
        assert found.edge_offset_px == pytest.approx(edge, abs=0.1)


def test_a_vertical_shift_of_two_pixels_is_refused(rig: Path, tmp_path: Path) -> None:
    shifted = _warped(rig, tmp_path / "shifted", np.float64([[1, 0, 0], [0, 1, 2.0]]))
    with pytest.raises(BadInputError) as err:
        check_rectified(plain_drives(shifted)[0])
    message = str(err.value)
    assert "\n" not in message and "not rectified" in message and "rectify them" in message
    shift = re.search(r"matched features are ([0-9.]+) px apart vertically at the image's centre", message)
    assert shift is not None, message
    assert float(shift.group(1)) == pytest.approx(2.0, abs=0.2)
    assert "rolled by" not in message


def test_the_fit_sees_a_roll_that_the_median_does_not() -> None:
    """Offsets of a roll about the centre (slope 0.02, no shift) with 10% gross outliers: their
    median is ~0, the fit finds the slope and the shift."""
    rng = np.random.default_rng(0)
    u = rng.uniform(-255.5, 255.5, 600)
    dy = 0.02 * u + rng.normal(0, 0.1, u.size)
    bad = rng.choice(u.size, 60, replace=False)
    dy[bad] = rng.uniform(-40, 40, bad.size)
    assert abs(np.median(dy)) < 0.5
    fit = fit_vertical_offsets(u, dy)
    assert fit.slope == pytest.approx(0.02, abs=5e-4) and abs(fit.shift_px) < 0.05
    assert fit.roll_deg == pytest.approx(math.degrees(math.atan(0.02)), abs=0.03)
    assert fit.edge_offset_px(512) == pytest.approx(0.02 * 256, abs=0.15)
    assert 520 <= fit.inliers <= 560  # the outliers cut, the rest kept
    shifted = fit_vertical_offsets(u, np.where(np.isin(np.arange(u.size), bad), dy, 1.5 + rng.normal(0, 0.1, u.size)))
    assert shifted.shift_px == pytest.approx(1.5, abs=0.05) and abs(shifted.slope) < 5e-4
