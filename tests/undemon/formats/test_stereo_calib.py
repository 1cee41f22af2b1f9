"""A plain stereo folder's calibration: undemon's calib.yaml and OpenCV's own stereo calibration
files (``cv2.FileStorage`` YAML and XML, as ``stereoCalibrate`` + ``stereoRectify`` leave them)."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import pytest

from undemon.errors import BadInputError
from undemon.formats import camera_from_calibration, find_calibration
from undemon.formats.plain import plain_drives
from undemon.formats.stereo_calib import read_stereo_calibration

CALIB_YAML = """# a ZED-like rig at 1280x720
fx: 700.25
fy: 700.25
cx: 639.5
cy: 359.5
baseline: 0.12
fps: 30
"""
W, H = 1280, 720


def _opencv_rig(path: Path, units: float = 1.0) -> None:
    """Write, with cv2.FileStorage, what stereoRectify makes of a rig whose cameras differ (focal
    length, distortion, a 0.5-degree toe-in): K1, D1, K2, D2, R, T, R1, R2, P1, P2, Q. ``units``:
    metres per unit of T (0.001: a calibration target measured in millimetres)."""
    K1 = np.array([[700.25, 0, 641.0], [0, 700.25, 358.0], [0, 0, 1]])
    K2 = np.array([[703.0, 0, 636.0], [0, 702.5, 361.0], [0, 0, 1]])
    D1, D2 = np.array([[-0.17, 0.02, 1e-4, -2e-4, 0.0]]), np.array([[-0.16, 0.02, 0.0, 1e-4, 0.0]])
    R = cv2.Rodrigues(np.array([0.0, np.radians(0.5), 0.0]))[0]
    T = np.array([[-0.12 / units], [0.0], [0.0]])
    R1, R2, P1, P2, Q, _, _ = cv2.stereoRectify(K1, D1, K2, D2, (W, H), R, T, flags=cv2.CALIB_ZERO_DISPARITY,
                                                alpha=0)
    fs = cv2.FileStorage(str(path), cv2.FILE_STORAGE_WRITE)
    fs.write("image_width", W)
    fs.write("image_height", H)
    for key, value in (("K1", K1), ("D1", D1), ("K2", K2), ("D2", D2), ("R", R), ("T", T), ("R1", R1),
                       ("R2", R2), ("P1", P1), ("P2", P2), ("Q", Q)):
        fs.write(key, value)
    fs.release()
    return P1, P2


def test_calib_yaml_and_opencvs_files_give_the_same_camera(tmp_path: Path) -> None:
    P1, P2 = _opencv_rig(tmp_path / "opencv.yaml")
    assert "!!opencv-matrix" in (tmp_path / "opencv.yaml").read_text()  # the file users have
    # the calib.yaml a user writes from that rectification: P1's intrinsics, -P2[0,3] / P2[0,0]
    numbers = {"fx": P1[0, 0], "fy": P1[1, 1], "cx": P1[0, 2], "cy": P1[1, 2], "baseline": -P2[0, 3] / P2[0, 0]}
    (tmp_path / "calib.yaml").write_text("".join(f"{k}: {float(v)!r}\n" for k, v in numbers.items()))
    _opencv_rig(tmp_path / "opencv.xml")
    ours = camera_from_calibration(tmp_path / "calib.yaml", W, H)
    for name in ("opencv.yaml", "opencv.xml"):
        cam, baseline = camera_from_calibration(tmp_path / name, W, H)
        assert (cam.fx, cam.fy, cam.cx, cam.cy, cam.width, cam.height) == \
            (ours[0].fx, ours[0].fy, ours[0].cx, ours[0].cy, W, H)
        assert baseline == ours[1]
    assert ours[1] == pytest.approx(0.12, rel=1e-6)  # the rectified baseline of a 0.12 m rig
    rig = read_stereo_calibration(tmp_path / "opencv.yaml")
    assert rig.size == (W, H) and rig.has_rectification_inputs  # K1 D1 K2 D2 R T: could rectify raw frames
    # at half the stored size: the intrinsics scale (pixel centres: (c + 0.5) / 2 - 0.5)
    half = rig.camera(W // 2, H // 2)
    assert half.fx == pytest.approx(P1[0, 0] / 2) and half.cx == pytest.approx((P1[0, 2] + 0.5) / 2 - 0.5)


def test_calib_yaml_fields(tmp_path: Path) -> None:
    (tmp_path / "calib.yaml").write_text(CALIB_YAML)
    rig = read_stereo_calibration(tmp_path / "calib.yaml")
    assert (rig.fx, rig.fy, rig.cx, rig.cy, rig.baseline_m, rig.fps, rig.size) == \
        (700.25, 700.25, 639.5, 359.5, 0.12, 30.0, None)
    (tmp_path / "b.yaml").write_text("fx: 500\ncx: 320\ncy: 240\nbaseline: 0.2\n")  # fy = fx, no fps
    rig = read_stereo_calibration(tmp_path / "b.yaml")
    assert rig.fy == 500.0 and rig.fps is None and not rig.has_rectification_inputs
    cam = rig.camera(640, 480)
    assert (cam.fx, cam.cx, cam.width) == (500.0, 320.0, 640) and "b.yaml" in cam.source


@pytest.mark.parametrize("text, message", [
    ("fx: 700\ncx: 640\ncy: 360\nbaseline: 120\n", "looks like millimetres, not metres: give 0.12"),
    ("fx: 700\ncx: 640\ncy: 360\nbaseline: 12\n", "looks like centimetres, not metres: give 0.12"),
    ("fx: 700\ncx: 640\ncy: 360\nbaseline: 7\n", "looks like centimetres, not metres: give 0.07"),
    ("fx: 700\ncx: 640\ncy: 360\nbaseline: -0.12\n", "not positive: the right camera must sit to the right"),
    ("fx: 700\ncx: 640\nbaseline: 0.12\n", "missing cy"),
    ("fx: -700\ncx: 640\ncy: 360\nbaseline: 0.12\n", "focal lengths must be > 0"),
    ("fx: 700\ncx: 640\ncy: 360\nbaseline: 0.12\nfps: 0\n", "fps 0 is not positive"),
    ("width: 640\n", "no camera found"),
    ("fx: [700, 701]\ncx: 640\ncy: 360\nbaseline: 0.12\n", "fx is not a number"),
    ("fx: [1, 2\n", "not a YAML/XML calibration OpenCV can read"),
])
def test_calibration_errors_name_the_file_and_the_fix(tmp_path: Path, text: str, message: str) -> None:
    (tmp_path / "calib.yaml").write_text(text)
    with pytest.raises(BadInputError, match="calib.yaml: ") as err:
        read_stereo_calibration(tmp_path / "calib.yaml")
    assert message in str(err.value) and "\n" not in str(err.value)


def test_opencv_millimetres_and_frames_of_another_shape_are_refused(tmp_path: Path) -> None:
    _opencv_rig(tmp_path / "mm.yaml", units=0.001)
    with pytest.raises(BadInputError, match=r"-P2\[0,3\]/P2\[0,0\]\) looks like millimetres"):
        read_stereo_calibration(tmp_path / "mm.yaml")
    _opencv_rig(tmp_path / "rig.yaml")
    with pytest.raises(BadInputError, match="calibrated at 1280x720, but the frames are 640x480"):
        read_stereo_calibration(tmp_path / "rig.yaml").camera(640, 480)
    assert read_stereo_calibration(tmp_path / "rig.yaml").camera(427, 240).width == 427  # a resize's rounding


def test_plain_folders_find_their_calibration(tmp_path: Path) -> None:
    one = tmp_path / "one"
    for sub in ("left", "right"):
        (one / sub).mkdir(parents=True)
        (one / sub / "f1.png").write_bytes(b"")
    (one / "calib.yaml").write_text(CALIB_YAML)
    assert find_calibration(one / "left" / "f1.png") == one / "calib.yaml"
    assert find_calibration(one) == find_calibration(one / "left") == one / "calib.yaml"
    many = tmp_path / "many"  # drives sharing the root's calibration, one with its own
    for drive in ("d1", "d2"):
        for sub in ("left", "right"):
            (many / drive / sub).mkdir(parents=True)
            (many / drive / sub / "000000.png").write_bytes(b"")
    (many / "calib.yaml").write_text(CALIB_YAML)
    _opencv_rig(many / "d2" / "calib.xml")
    assert find_calibration(many / "d1" / "left" / "x.png") == many / "calib.yaml"
    assert find_calibration(many / "d2") == many / "d2" / "calib.xml"
    assert find_calibration(tmp_path / "loose" / "left.png") is None
    (one / "left" / "f2.png").write_bytes(b"")
    drives = plain_drives(one)
    assert [d.name for d in drives] == ["one"] and [p.name for p in drives[0].left] == ["f1.png", "f2.png"]
    assert [d.rig.baseline_m for d in plain_drives(many)] == [0.12, pytest.approx(0.12, rel=1e-6)]
    (many / "d1" / "right" / "000000.png").unlink()
    (many / "d1" / "right").rmdir()
    with pytest.raises(BadInputError, match="d1: no right/ folder beside left/"):
        plain_drives(many)
