"""KITTI calibration files: parsing real-style text, round trips, errors, camera helpers."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from undemon.errors import BadInputError
from undemon.formats import (
    camera_from_calibration,
    camera_from_cam_to_cam,
    camera_from_odometry_calib,
    find_calibration,
    read_cam_to_cam,
    read_object_calib,
    read_odometry_calib,
    read_velo_to_cam,
    stereo_from_projections,
    write_cam_to_cam,
    write_odometry_calib,
    write_velo_to_cam,
)

# A calib_cam_to_cam.txt in KITTI raw's format (numbers of the 2011_09_26 recording day).
CAM_TO_CAM = """calib_time: 09-Jan-2012 13:57:47
corner_dist: 9.950000e-02
S_00: 1.392000e+03 5.120000e+02
K_00: 9.842439e+02 0.000000e+00 6.900000e+02 0.000000e+00 9.808141e+02 2.331966e+02 0.000000e+00 0.000000e+00 1.000000e+00
D_00: -3.728755e-01 2.037299e-01 2.219027e-03 1.383707e-03 -7.233722e-02
R_00: 1.000000e+00 0.000000e+00 0.000000e+00 0.000000e+00 1.000000e+00 0.000000e+00 0.000000e+00 0.000000e+00 1.000000e+00
T_00: 2.573699e-16 -1.059758e-16 1.614870e-16
S_rect_00: 1.242000e+03 3.750000e+02
R_rect_00: 9.999239e-01 9.837760e-03 -7.445048e-03 -9.869795e-03 9.999421e-01 -4.278459e-03 7.402527e-03 4.351614e-03 9.999631e-01
P_rect_00: 7.215377e+02 0.000000e+00 6.095593e+02 0.000000e+00 0.000000e+00 7.215377e+02 1.728540e+02 0.000000e+00 0.000000e+00 0.000000e+00 1.000000e+00 0.000000e+00
S_02: 1.392000e+03 5.120000e+02
K_02: 9.597910e+02 0.000000e+00 6.960217e+02 0.000000e+00 9.569251e+02 2.241806e+02 0.000000e+00 0.000000e+00 1.000000e+00
D_02: -3.691481e-01 1.968681e-01 1.353473e-03 5.677587e-04 -6.770705e-02
R_02: 9.999758e-01 -5.267463e-03 -4.552439e-03 5.251945e-03 9.999804e-01 -3.413835e-03 4.570332e-03 3.389843e-03 9.999838e-01
T_02: 5.956621e-02 2.900141e-04 2.577209e-03
S_rect_02: 1.242000e+03 3.750000e+02
R_rect_02: 9.998817e-01 1.511453e-02 -2.841595e-03 -1.511724e-02 9.998853e-01 -9.338510e-04 2.827154e-03 9.766976e-04 9.999955e-01
P_rect_02: 7.215377e+02 0.000000e+00 6.095593e+02 4.485728e+01 0.000000e+00 7.215377e+02 1.728540e+02 2.163791e-01 0.000000e+00 0.000000e+00 1.000000e+00 2.745884e-03
S_03: 1.392000e+03 5.120000e+02
K_03: 9.037596e+02 0.000000e+00 6.957519e+02 0.000000e+00 9.019653e+02 2.242509e+02 0.000000e+00 0.000000e+00 1.000000e+00
D_03: -3.639558e-01 1.788651e-01 6.029694e-04 -3.922424e-04 -5.382460e-02
R_03: 9.995599e-01 1.699522e-02 -2.431313e-02 -1.704422e-02 9.998531e-01 -1.809756e-03 2.427880e-02 2.223358e-03 9.997028e-01
T_03: -4.731050e-01 5.551470e-03 -5.250882e-03
S_rect_03: 1.242000e+03 3.750000e+02
R_rect_03: 9.998321e-01 -7.193136e-03 1.685599e-02 7.232804e-03 9.999712e-01 -2.293585e-03 -1.683901e-02 2.415116e-03 9.998553e-01
P_rect_03: 7.215377e+02 0.000000e+00 6.095593e+02 -3.395242e+02 0.000000e+00 7.215377e+02 1.728540e+02 2.199936e+00 0.000000e+00 0.000000e+00 1.000000e+00 2.729905e-03
"""

VELO_TO_CAM = """calib_time: 15-Mar-2012 11:37:16
R: 7.533745e-03 -9.999714e-01 -6.166020e-04 1.480249e-02 7.280733e-04 -9.998902e-01 9.998621e-01 7.523790e-03 1.480755e-02
T: -4.069766e-03 -7.631618e-02 -2.717806e-01
delta_f: 0.000000e+00 0.000000e+00
delta_c: 0.000000e+00 0.000000e+00
"""

# KITTI odometry sequence 00 calib.txt.
ODOMETRY = """P0: 7.188560000000e+02 0.000000000000e+00 6.071928000000e+02 0.000000000000e+00 0.000000000000e+00 7.188560000000e+02 1.852157000000e+02 0.000000000000e+00 0.000000000000e+00 0.000000000000e+00 1.000000000000e+00 0.000000000000e+00
P1: 7.188560000000e+02 0.000000000000e+00 6.071928000000e+02 -3.861448000000e+02 0.000000000000e+00 7.188560000000e+02 1.852157000000e+02 0.000000000000e+00 0.000000000000e+00 0.000000000000e+00 1.000000000000e+00 0.000000000000e+00
P2: 7.188560000000e+02 0.000000000000e+00 6.071928000000e+02 4.538225000000e+01 0.000000000000e+00 7.188560000000e+02 1.852157000000e+02 -1.130887000000e-01 0.000000000000e+00 0.000000000000e+00 1.000000000000e+00 3.779761000000e-03
P3: 7.188560000000e+02 0.000000000000e+00 6.071928000000e+02 -3.372877000000e+02 0.000000000000e+00 7.188560000000e+02 1.852157000000e+02 2.369057000000e+00 0.000000000000e+00 0.000000000000e+00 1.000000000000e+00 4.915215000000e-03
Tr: 4.276802385584e-04 -9.999672484946e-01 -8.084491683471e-03 -1.198459927713e-02 -7.210626507497e-03 8.081198471645e-03 -9.999413164504e-01 -5.403984729748e-02 9.999738645903e-01 4.859485810390e-04 -7.206933692422e-03 -2.921968648686e-01
"""


def _write(tmp_path: Path, name: str, text: str) -> Path:
    path = tmp_path / name
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text)
    return path


def test_read_cam_to_cam_shapes_and_values(tmp_path: Path) -> None:
    calib = read_cam_to_cam(_write(tmp_path, "calib_cam_to_cam.txt", CAM_TO_CAM))
    assert "calib_time" not in calib
    assert calib["K_00"].shape == (3, 3) and calib["R_rect_00"].shape == (3, 3)
    assert calib["T_03"].shape == (3,) and calib["S_rect_02"].shape == (2,)
    assert calib["P_rect_02"].shape == (3, 4) and calib["D_02"].shape == (5,)
    assert calib["P_rect_03"][0, 3] == pytest.approx(-339.5242)
    assert calib["R_rect_00"][2, 1] == pytest.approx(4.351614e-03)
    assert calib["S_rect_02"].tolist() == [1242.0, 375.0]
    assert calib["corner_dist"].tolist() == [0.0995]


def test_camera_from_cam_to_cam_uses_rectified_left_right(tmp_path: Path) -> None:
    path = _write(tmp_path, "calib_cam_to_cam.txt", CAM_TO_CAM)
    cam, baseline = camera_from_cam_to_cam(path)
    assert (cam.width, cam.height) == (1242, 375)
    assert (cam.fx, cam.fy, cam.cx, cam.cy) == pytest.approx((721.5377, 721.5377, 609.5593, 172.854))
    assert baseline == pytest.approx(339.5242 / 721.5377 + 44.85728 / 721.5377)
    assert 0.52 < baseline < 0.55
    assert cam.source == str(path)
    cam2, _ = camera_from_cam_to_cam(path, width=1240, height=376)
    assert (cam2.width, cam2.height, cam2.fx) == (1240, 376, cam.fx)


def test_cam_to_cam_round_trip(tmp_path: Path) -> None:
    calib = read_cam_to_cam(_write(tmp_path, "in.txt", CAM_TO_CAM))
    out = tmp_path / "out" / "calib_cam_to_cam.txt"
    write_cam_to_cam(out, calib)
    again = read_cam_to_cam(out)
    assert list(again) == list(calib)
    for key in calib:
        np.testing.assert_allclose(again[key], calib[key], rtol=1e-12, atol=1e-300)
    assert out.read_text().startswith("calib_time: ")


def test_velo_to_cam_read_and_round_trip(tmp_path: Path) -> None:
    T = read_velo_to_cam(_write(tmp_path, "calib_velo_to_cam.txt", VELO_TO_CAM))
    assert T.shape == (4, 4)
    np.testing.assert_array_equal(T[3], [0, 0, 0, 1])
    assert T[0, 1] == pytest.approx(-9.999714e-01) and T[2, 3] == pytest.approx(-2.717806e-01)
    write_velo_to_cam(tmp_path / "again.txt", T)
    np.testing.assert_allclose(read_velo_to_cam(tmp_path / "again.txt"), T, rtol=1e-12)
    write_velo_to_cam(tmp_path / "again34.txt", T[:3])
    np.testing.assert_allclose(read_velo_to_cam(tmp_path / "again34.txt"), T, rtol=1e-12)


def test_odometry_calib_read_camera_and_round_trip(tmp_path: Path) -> None:
    path = _write(tmp_path, "calib.txt", ODOMETRY)
    m = read_odometry_calib(path)
    assert sorted(m) == ["P0", "P1", "P2", "P3", "Tr"] and all(v.shape == (3, 4) for v in m.values())
    cam, baseline = camera_from_odometry_calib(path, 1241, 376)
    assert (cam.fx, cam.cx, cam.cy, cam.width, cam.height) == pytest.approx((718.856, 607.1928, 185.2157, 1241, 376))
    assert baseline == pytest.approx(337.2877 / 718.856 + 45.38225 / 718.856)
    rng = np.random.default_rng(3)
    mats = [rng.normal(size=(3, 4)) * 100 for _ in range(4)]
    Tr = np.eye(4)
    Tr[:3] = rng.normal(size=(3, 4))
    write_odometry_calib(tmp_path / "w" / "calib.txt", *mats, Tr)
    back = read_odometry_calib(tmp_path / "w" / "calib.txt")
    for key, value in zip(["P0", "P1", "P2", "P3", "Tr"], [*mats, Tr[:3]]):
        np.testing.assert_allclose(back[key], value, rtol=1e-12)


def test_stereo_from_projections_formula() -> None:
    P2 = np.array([[700.0, 0, 300, 35.0], [0, 710, 180, 0], [0, 0, 1, 0]])
    P3 = P2.copy()
    P3[0, 3] = -343.0
    fx, fy, cx, cy, b = stereo_from_projections(P2, P3)
    assert (fx, fy, cx, cy) == (700.0, 710.0, 300.0, 180.0)
    assert b == pytest.approx(343.0 / 700.0 + 35.0 / 700.0)
    with pytest.raises(BadInputError, match="shape"):
        stereo_from_projections(P2[:2], P3)


@pytest.mark.parametrize("text, message", [
    (ODOMETRY.replace("P3:", "Q3:"), "missing P3"),
    (ODOMETRY.replace("7.188560000000e+02", "7.18x", 1), "not a number"),
    (ODOMETRY.replace(" 4.915215000000e-03", ""), "11 numbers"),
    ("P0 1 2 3\n", "expected 'key: numbers'"),
])
def test_odometry_calib_errors_name_file_and_problem(tmp_path: Path, text: str, message: str) -> None:
    path = _write(tmp_path, "calib.txt", text)
    with pytest.raises(BadInputError, match=message) as info:
        read_odometry_calib(path)
    assert str(path) in str(info.value)


def test_calib_errors_missing_file_and_keys(tmp_path: Path) -> None:
    with pytest.raises(BadInputError, match="not found"):
        read_odometry_calib(tmp_path / "nope.txt")
    bad = _write(tmp_path, "c2c.txt", CAM_TO_CAM.replace("P_rect_03", "X_rect_03"))
    with pytest.raises(BadInputError, match="P_rect_03"):
        read_cam_to_cam(bad)
    short = _write(tmp_path, "c2c_short.txt", CAM_TO_CAM.replace("K_00: 9.842439e+02 ", "K_00: "))
    with pytest.raises(BadInputError, match="K_00 has 8 numbers"):
        read_cam_to_cam(short)
    with pytest.raises(BadInputError, match="missing R"):
        read_velo_to_cam(_write(tmp_path, "v.txt", "T: 1 2 3\n"))
    swapped = _write(tmp_path, "swapped.txt", ODOMETRY.replace("P2:", "PX:").replace("P3:", "P2:").replace("PX:", "P3:"))
    with pytest.raises(BadInputError, match="not to the right"):
        camera_from_odometry_calib(swapped, 1241, 376)


def test_find_calibration_odometry_and_raw(tmp_path: Path) -> None:
    seq = tmp_path / "dataset" / "sequences" / "00"
    (seq / "image_2").mkdir(parents=True)
    (seq / "image_2" / "000000.png").write_bytes(b"")
    _write(seq, "calib.txt", ODOMETRY)
    assert find_calibration(seq / "image_2" / "000000.png") == seq / "calib.txt"
    assert find_calibration(seq) == seq / "calib.txt"
    date = tmp_path / "raw" / "2011_09_26"
    img_dir = date / "2011_09_26_drive_0002_sync" / "image_02" / "data"
    img_dir.mkdir(parents=True)
    _write(date, "calib_cam_to_cam.txt", CAM_TO_CAM)
    assert find_calibration(img_dir / "0000000069.png") == date / "calib_cam_to_cam.txt"
    assert find_calibration(date / "2011_09_26_drive_0002_sync") == date / "calib_cam_to_cam.txt"
    assert find_calibration(img_dir) == date / "calib_cam_to_cam.txt"
    lonely = tmp_path / "a" / "b"
    lonely.mkdir(parents=True)
    assert find_calibration(lonely / "x.png") is None
    # not a KITTI place: next to a photo, or up to 3 folders above it (the old search found these)
    _write(tmp_path / "a", "calib.txt", ODOMETRY)
    assert find_calibration(tmp_path / "a" / "x.png") is None
    assert find_calibration(lonely / "x.png") is None
    assert find_calibration(seq / "image_3" / "000000.png") is None  # camera 3: calib.txt's P2 is not its camera


def _object_calib_text() -> str:
    """A 3D-object ``calib/NNNNNN.txt`` in the benchmark's format, built from the raw files above
    (P0, P2, P3 = P_rect_00, 02, 03, P1 = camera 1 0.54 m right of camera 0, R0_rect = R_rect_00,
    Tr_velo_to_cam = velo_to_cam, an IMU line)."""
    raw = {ln.split(":")[0]: ln.split(":", 1)[1].split() for ln in CAM_TO_CAM.splitlines() if ":" in ln}
    raw["P_rect_01"] = list(raw["P_rect_00"])
    raw["P_rect_01"][3] = "-3.875744e+02"
    velo = {ln.split(":")[0]: ln.split(":", 1)[1].split() for ln in VELO_TO_CAM.splitlines() if ":" in ln}
    R, T = np.array(velo["R"], float).reshape(3, 3), np.array(velo["T"], float)
    tr = " ".join(f"{v:.12e}" for v in np.hstack([R, T[:, None]]).ravel())
    lines = [f"P{i}: " + " ".join(f"{float(v):.12e}" for v in raw[f"P_rect_0{i}"]) for i in range(4)]
    lines += ["R0_rect: " + " ".join(f"{float(v):.12e}" for v in raw["R_rect_00"]), f"Tr_velo_to_cam: {tr}",
              "Tr_imu_to_velo: " + " ".join(f"{v:.12e}" for v in np.hstack([np.eye(3), np.ones((3, 1))]).ravel())]
    return "\n".join(lines) + "\n"


def test_object_calib_read_and_its_camera(tmp_path: Path) -> None:
    path = _write(tmp_path, "000008.txt", _object_calib_text())
    calib = read_object_calib(path)
    assert calib["R0_rect"].shape == (3, 3) and calib["Tr_velo_to_cam"].shape == (3, 4)
    assert calib["R0_rect"][0, 1] == pytest.approx(9.837760e-03)
    assert calib["Tr_velo_to_cam"][2, 3] == pytest.approx(-2.717806e-01)
    cam, baseline = camera_from_calibration(path, 1242, 375)
    assert (cam.fx, cam.cx, cam.cy) == (721.5377, 609.5593, 172.854)
    # (-(-339.5242) + 44.85728) / 721.5377: camera 2 sits 6 cm left of camera 0, camera 3 47 cm right of it
    assert baseline == pytest.approx((339.5242 + 44.85728) / 721.5377, rel=1e-9)
    raw = camera_from_calibration(_write(tmp_path, "calib_cam_to_cam.txt", CAM_TO_CAM), 1242, 375)
    assert raw[0].fx == cam.fx and raw[1] == pytest.approx(baseline)  # the same day, read from raw's format
    with pytest.raises(BadInputError, match="missing R0_rect, Tr_velo_to_cam"):
        read_object_calib(_write(tmp_path, "odo.txt", ODOMETRY.replace("Tr:", "Xr:")))


def test_find_calibration_per_frame_layouts(tmp_path: Path) -> None:
    """Stereo 2015: training/calib_cam_to_cam/000000.txt for image_2/000000_10.png and _11.png; the
    object benchmark: training/calib/000008.txt for image_2/000008.png; a folder of them has none."""
    stereo = tmp_path / "stereo2015" / "training"
    (stereo / "image_2").mkdir(parents=True)
    for frame in ("000000", "000001"):
        _write(stereo / "calib_cam_to_cam", f"{frame}.txt", CAM_TO_CAM)
    assert find_calibration(stereo / "image_2" / "000000_10.png") == stereo / "calib_cam_to_cam" / "000000.txt"
    assert find_calibration(stereo / "image_2" / "000001_11.png") == stereo / "calib_cam_to_cam" / "000001.txt"
    assert find_calibration(stereo / "image_2" / "000002_10.png") is None  # no file for that frame
    assert find_calibration(stereo / "image_2") is None and find_calibration(stereo) is None
    obj = tmp_path / "object" / "training"
    (obj / "image_2").mkdir(parents=True)
    _write(obj / "calib", "000008.txt", _object_calib_text())
    assert find_calibration(obj / "image_2" / "000008.png") == obj / "calib" / "000008.txt"
    assert find_calibration(obj / "image_2" / "000009.png") is None
    assert find_calibration(obj / "image_3" / "000008.png") is None  # camera 3: P2 is not its camera
    assert find_calibration(obj / "image_2" / "photo.png") is None  # not a frame name
    # an odometry sequence keeps its one calib.txt
    _write(obj, "calib.txt", ODOMETRY)
    assert find_calibration(obj / "image_2" / "000008.png") == obj / "calib" / "000008.txt"  # the frame's own wins
    assert find_calibration(obj / "image_2" / "000009.png") == obj / "calib.txt"
