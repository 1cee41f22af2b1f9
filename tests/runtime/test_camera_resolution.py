"""Camera intrinsics: explicit flags, then a calibration file where the KITTI layouts put it, then the
training camera fitted to the image (square pixels for other aspect ratios)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from undemon.camera import Camera
from undemon.errors import BadInputError
from undemon.formats import write_cam_to_cam, write_odometry_calib
from undemon.runtime.intrinsics import CameraFlags, resolve_camera

TRAINING = Camera(180.0, 175.0, 127.0, 63.0, 256, 128, source="model training camera")


def _projections(fx: float, cx: float, cy: float, baseline: float) -> tuple[np.ndarray, np.ndarray]:
    P2 = np.array([[fx, 0, cx, 0.0], [0, fx, cy, 0], [0, 0, 1, 0]])
    P3 = P2.copy()
    P3[0, 3] = -fx * baseline
    return P2, P3


def _odometry_seq(root: Path, fx: float = 700.0) -> Path:
    (root / "image_2").mkdir(parents=True)
    P2, P3 = _projections(fx, 600.0, 180.0, 0.54)
    write_odometry_calib(root / "calib.txt", P2, P2, P2, P3, np.eye(4))
    return root / "image_2" / "000000.png"


def test_order_of_preference(tmp_path: Path) -> None:
    image = _odometry_seq(tmp_path / "seq")
    flags = CameraFlags(fx=500.0)
    cam = resolve_camera(image, 1242, 375, None, TRAINING)  # no flags: the calibration file
    assert cam.fx == 700.0 and cam.cx == 600.0 and "calib.txt" in cam.source and (cam.width, cam.height) == (1242, 375)
    cam = resolve_camera(image, 1242, 375, flags, TRAINING)  # explicit flags win, and the camera line says so
    assert (cam.fx, cam.cx) == (500.0, 620.5)  # the image centre: (W - 1) / 2 and cam.source.startswith("flags")
    assert "win over the calibration file" in cam.source and "calib.txt" in cam.source
    loose = tmp_path / "loose.png"
    cam = resolve_camera(loose, 1000, 500, flags, TRAINING)  # no calibration: the flags
    assert (cam.fx, cam.fy, cam.cx, cam.cy) == (500.0, 500.0, 499.5, 249.5) and cam.source.startswith("flags")
    cam = resolve_camera(loose, 512, 256, None, TRAINING)  # nothing: the training camera, scaled
    # fx by the width, square pixels; the principal point as a pixel centre: (c + 0.5) * 2 - 0.5
    assert (cam.fx, cam.fy, cam.cx, cam.cy) == (360.0, 360.0, 254.5, 126.5)
    assert cam.source == "model training camera scaled to 512x256 (square pixels: fy = fx)"


def test_raw_drive_calibration(tmp_path: Path) -> None:
    date = tmp_path / "2011_09_26"
    frames = date / "2011_09_26_drive_0001_sync" / "image_02" / "data"
    frames.mkdir(parents=True)
    P2, P3 = _projections(721.5, 609.6, 172.9, 0.537)
    write_cam_to_cam(date / "calib_cam_to_cam.txt", {"S_rect_02": np.array([1242.0, 375.0]), "P_rect_02": P2,
                                                      "P_rect_03": P3})
    cam = resolve_camera(frames / "0000000000.png", 1242, 375, None, TRAINING)
    assert cam.fx == 721.5 and "calib_cam_to_cam.txt" in cam.source


def test_bad_flags_and_bad_calibration(tmp_path: Path) -> None:
    with pytest.raises(BadInputError, match="--fy/--cx/--cy need --fx"):
        resolve_camera(None, 100, 50, CameraFlags(cx=3.0), TRAINING)
    with pytest.raises(BadInputError, match="outside the 100x50 image"):
        resolve_camera(None, 100, 50, CameraFlags(fx=50.0, cx=300.0), TRAINING)
    with pytest.raises(BadInputError, match="> 0"):
        resolve_camera(None, 100, 50, CameraFlags(fx=-5.0), TRAINING)
    seq = tmp_path / "seq"
    (seq / "image_2").mkdir(parents=True)
    (seq / "calib.txt").write_text("P0: 1 2 3\nP2: a b c\n")
    with pytest.raises(BadInputError, match="calib.txt"):
        resolve_camera(seq / "image_2" / "x.png", 100, 50, None, TRAINING)
    image = _odometry_seq(tmp_path / "other")
    with pytest.raises(BadInputError, match="does not fit these images"):  # cx = 600 in a 300-px image
        resolve_camera(image, 300, 100, None, TRAINING)


def test_only_the_kitti_layout_places_are_searched(tmp_path: Path) -> None:
    """A calib.txt next to a loose photo, or folders above it, is not the photo's calibration."""
    _odometry_seq(tmp_path / "project")  # project/calib.txt (fx 700) and project/image_2/
    for image in (tmp_path / "project" / "photo.png",  # next to it
                  tmp_path / "project" / "holiday" / "photo.png",  # one folder below it
                  tmp_path / "project" / "a" / "b" / "photo.png",  # two below
                  tmp_path / "project" / "image_3" / "000000.png"):  # the right camera: P3, not P2
        cam = resolve_camera(image, 512, 256, None, TRAINING)
        assert cam.source.startswith("model training camera"), (image, cam.source)
    cam = resolve_camera(tmp_path / "project" / "image_2" / "000000.png", 1242, 375, None, TRAINING)
    assert cam.fx == 700.0
    cam = resolve_camera(tmp_path / "project", 1242, 375, None, TRAINING)  # the sequence folder
    assert cam.fx == 700.0


def test_the_training_camera_keeps_square_pixels_on_another_aspect_ratio() -> None:
    kitti = Camera(721.5, 721.5, 609.6, 172.9, 1242, 375, source="training")
    cam = resolve_camera(None, 4032, 3024, None, kitti)  # a 4:3 phone photo
    assert cam.fx == pytest.approx(721.5 * 4032 / 1242) and cam.fy == pytest.approx(cam.fx)  # was fy = 5818
    assert cam.cx == pytest.approx(610.1 * 4032 / 1242 - 0.5) and cam.cy == pytest.approx(173.4 * 3024 / 375 - 0.5)
    assert "square pixels" in cam.source and "aspect ratio 1.33" in cam.source
    same = resolve_camera(None, 621, 188, None, kitti)  # the same aspect ratio: plain scaling, no remark
    assert same.fx == pytest.approx(721.5 / 2) and same.fy == same.fx and "square" not in same.source
    # a camera recorded at the network size (squashed KITTI frames): square pixels on a KITTI image
    net = Camera(148.72, 246.28, 125.64, 59.00, 256, 128, source="training")
    on_kitti = resolve_camera(None, 1242, 375, None, net)
    assert on_kitti.fx == pytest.approx(721.5, abs=0.1) and on_kitti.fy == pytest.approx(on_kitti.fx)
    # no jump at the training aspect ratio: square pixels there too, and on the network's own size
    for w, h in ((512, 256), (510, 256), (514, 256), (256, 128)):
        fit = resolve_camera(None, w, h, None, net)
        assert fit.fx == pytest.approx(148.72 * w / 256) and fit.fy == fit.fx
    # the Python API (no resolve_camera) fits the training camera the same way
    from undemon.runtime.depth import camera_for_image

    assert camera_for_image(None, kitti, 4032, 3024).fy == pytest.approx(cam.fy)
