"""KITTI's per-frame calibration layouts, end to end: stereo 2015 (``training/image_2/NNNNNN_10.png``
with ``training/calib_cam_to_cam/NNNNNN.txt`` and ``disp_noc_0/``) and the 3D object benchmark
(``training/image_2/NNNNNN.png`` with ``calib/NNNNNN.txt`` and ``velodyne/NNNNNN.bin``).

``undemon-infer depth`` takes each frame's own camera, and ``undemon-eval depth`` scores the same
frames with the same camera, so the saved depths and a model run in-process give the same figures;
D1-all judges the model's own disparity in both.
"""

from __future__ import annotations

import json
from pathlib import Path

import cv2
import numpy as np
import pytest

from cli_checks import run
from undemon.cli.evaluate import main as eval_main
from undemon.cli.infer import main as infer_main
from undemon.formats import write_cam_to_cam, write_velodyne

W, H = 1242, 375
#: the focal lengths of stereo 2015's recording days (pixels); the tiny model's camera is another
FX = {"000000": 707.0493, "000001": 721.5377}
RIG_BASELINE_M = 0.30  # not the model's 0.54 m: converting with the wrong one shows in D1-all


def _picture(seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return cv2.resize(rng.integers(0, 255, (24, 80, 3), dtype=np.uint8), (W, H), interpolation=cv2.INTER_CUBIC)


def _rectified(fx: float, baseline: float, cam_offset_m: float = 0.06) -> tuple[np.ndarray, np.ndarray]:
    """(P_rect_02, P_rect_03) of a rig whose camera 2 sits ``cam_offset_m`` left of camera 0."""
    P2 = np.array([[fx, 0, 609.5593, fx * cam_offset_m], [0, fx, 172.854, 0.2163791], [0, 0, 1, 2.745884e-3]])
    P3 = P2.copy()
    P3[0, 3] = fx * (cam_offset_m - baseline)
    return P2, P3


def _cam_to_cam(fx: float, baseline: float) -> dict[str, np.ndarray]:
    """A calib_cam_to_cam in KITTI's key order, cameras 00-03 (stereo 2015 writes one per frame)."""
    P2, P3 = _rectified(fx, baseline)
    P0 = np.array([[fx, 0, 609.5593, 0], [0, fx, 172.854, 0], [0, 0, 1, 0]])
    P1 = P0.copy()
    P1[0, 3] = -fx * 0.54
    calib: dict[str, np.ndarray] = {"corner_dist": np.array([9.95e-2])}
    for cam, P in zip(("00", "01", "02", "03"), (P0, P1, P2, P3)):
        calib.update({f"S_{cam}": np.array([1392.0, 512.0]), f"K_{cam}": np.array([[960.0, 0, 696], [0, 957, 224],
                                                                                     [0, 0, 1]]),
                      f"D_{cam}": np.array([-0.37, 0.2, 1e-3, 5e-4, -0.07]), f"R_{cam}": np.eye(3),
                      f"T_{cam}": np.array([0.06, 0, 0]), f"S_rect_{cam}": np.array([float(W), float(H)]),
                      f"R_rect_{cam}": np.eye(3), f"P_rect_{cam}": P})
    return calib


@pytest.fixture(scope="module")
def stereo2015(tmp_path_factory: pytest.TempPathFactory, tiny_model_dir: Path) -> Path:
    """Two frames of one picture with different cameras; ground-truth disparity = the tiny model's
    own disparity (so D1-all is 0 when the model's disparity is the one judged)."""
    from undemon.formats import write_disparity_png
    from undemon.runtime.bundle import ModelBundle
    from undemon.runtime.depth import DepthEstimator

    root = tmp_path_factory.mktemp("stereo2015")
    training = root / "training"
    for sub in ("image_2", "disp_noc_0", "calib_cam_to_cam"):
        (training / sub).mkdir(parents=True)
    picture = _picture(0)
    disparity = DepthEstimator(ModelBundle.load(tiny_model_dir, need=("disp",))).disparity_fraction(picture)
    gt = cv2.resize(disparity, (W, H), interpolation=cv2.INTER_LINEAR) * W
    gt[: int(0.4 * H)] = 0  # no ground truth in the sky
    for frame, fx in FX.items():
        cv2.imwrite(str(training / "image_2" / f"{frame}_10.png"), picture[:, :, ::-1])
        write_cam_to_cam(training / "calib_cam_to_cam" / f"{frame}.txt", _cam_to_cam(fx, RIG_BASELINE_M))
        write_disparity_png(training / "disp_noc_0" / f"{frame}_10.png", gt)
    (root / "split.txt").write_text("".join(f"training/image_2/{f}_10.png\n" for f in FX))
    return root


def test_infer_depth_uses_each_stereo2015_frames_own_camera(stereo2015: Path, tiny_model_dir: Path,
                                                            tmp_path: Path) -> None:
    res = run(infer_main, "depth", stereo2015 / "training" / "image_2", "--out", tmp_path, "--model", tiny_model_dir)
    assert res.exit_code == 0, res.output
    for frame, fx in FX.items():
        assert f"calib_cam_to_cam/{frame}.txt (fx={fx:.2f}" in res.output, res.output
    a, b = (np.load(tmp_path / f"{f}_10_depth.npy") for f in FX)
    # one picture, two cameras: depth = fx b / disparity follows each frame's fx
    np.testing.assert_allclose(b / a, FX["000001"] / FX["000000"], rtol=1e-5)


def test_eval_depth_on_stereo2015_agrees_with_infer_and_judges_the_models_disparity(
        stereo2015: Path, tiny_model_dir: Path, tmp_path: Path) -> None:
    res = run(infer_main, "depth", stereo2015 / "training" / "image_2", "--out", tmp_path / "pred",
              "--model", tiny_model_dir)
    assert res.exit_code == 0, res.output
    common = ["--data", stereo2015, "--split", stereo2015 / "split.txt"]
    res = run(eval_main, "depth", *common, "--model", tiny_model_dir, "--json", tmp_path / "model.json")
    assert res.exit_code == 0, res.output
    res = run(eval_main, "depth", *common, "--pred", tmp_path / "pred", "--model", tiny_model_dir,
              "--json", tmp_path / "folder.json")
    assert res.exit_code == 0, res.output
    model = json.loads((tmp_path / "model.json").read_text())
    folder = json.loads((tmp_path / "folder.json").read_text())
    assert model["num_images"] == folder["num_images"] == 2
    for key in ("abs_rel", "sq_rel", "rmse", "rmse_log", "d1"):
        assert folder[key] == pytest.approx(model[key], rel=1e-4), key
    # ground truth = the model's disparity: nothing is bad, through either path (converting the saved
    # depths back with the rig's 0.30 m instead of the model's 0.54 m would put every pixel 44 % off)
    assert model["d1_all"] == pytest.approx(0.0, abs=1e-9)
    assert folder["d1_all"] == pytest.approx(0.0, abs=1e-9)
    # metric depth against the rig's: the model says fx 0.54 / d, the rig fx 0.30 / d, in every frame
    assert model["abs_rel"] == pytest.approx(0.54 / RIG_BASELINE_M - 1, rel=1e-3)
    res = run(eval_main, "depth", *common, "--pred", tmp_path / "pred", "--baseline", RIG_BASELINE_M,
              "--json", tmp_path / "rig.json")
    assert res.exit_code == 0, res.output
    assert json.loads((tmp_path / "rig.json").read_text())["d1_all"] == pytest.approx(100.0)  # told the rig's


# ------------------------------------------------------------------------------- object layout

OBJECT_FX = 707.0493
#: R0_rect and Tr_velo_to_cam of a KITTI recording day (2011-09-26)
R0_RECT = np.array([[9.999239e-01, 9.837760e-03, -7.445048e-03], [-9.869795e-03, 9.999421e-01, -4.278459e-03],
                    [7.402527e-03, 4.351614e-03, 9.999631e-01]])
VELO_TO_CAM = np.array([[7.533745e-03, -9.999714e-01, -6.166020e-04, -4.069766e-03],
                        [1.480249e-02, 7.280733e-04, -9.998902e-01, -7.631618e-02],
                        [9.998621e-01, 7.523790e-03, 1.480755e-02, -2.717806e-01]])


def _numbers(a: np.ndarray) -> str:
    return " ".join(f"{v:.12e}" for v in np.asarray(a, dtype=np.float64).ravel())


def write_object_calib(path: Path, fx: float, baseline: float) -> np.ndarray:
    """Write a 3D-object ``calib/NNNNNN.txt`` (the benchmark's lines and order); returns its P2."""
    P2, P3 = _rectified(fx, baseline)
    P0 = np.array([[fx, 0, 609.5593, 0], [0, fx, 172.854, 0], [0, 0, 1, 0]])
    P1 = P0.copy()
    P1[0, 3] = -fx * 0.54
    lines = [f"P{i}: {_numbers(P)}" for i, P in enumerate((P0, P1, P2, P3))]
    lines += [f"R0_rect: {_numbers(R0_RECT)}", f"Tr_velo_to_cam: {_numbers(VELO_TO_CAM)}",
              f"Tr_imu_to_velo: {_numbers(np.hstack([np.eye(3), [[-0.81], [0.32], [-0.80]]]))}"]
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text("\n".join(lines) + "\n\n")  # the benchmark's files end in a blank line
    return P2


def scan_through_pixels(P2: np.ndarray, pixels: np.ndarray, depth_m: np.ndarray) -> np.ndarray:
    """[N, 4] velodyne points (x forward, y left, z up, reflectance) that land on the 0-based
    ``pixels`` [N, 2] (u, v) of camera 2 at ``depth_m`` under the devkit's convention (index =
    round(projection) - 1): built backwards through P2, R0_rect and Tr_velo_to_cam."""
    u, v = pixels[:, 0] + 1.0, pixels[:, 1] + 1.0  # the devkit's 1-based pixel centres
    z = depth_m - P2[2, 3]  # the third homogeneous coordinate is z + P2[2, 3]
    x = ((u * depth_m) - P2[0, 3] - P2[0, 2] * z) / P2[0, 0]
    y = ((v * depth_m) - P2[1, 3] - P2[1, 2] * z) / P2[1, 1]
    rect = np.stack([x, y, z], axis=1)
    cam0 = rect @ R0_RECT  # R0_rect^-1 = R0_rect^T (row vectors: X @ R = R^T X)
    velo = (cam0 - VELO_TO_CAM[:, 3]) @ np.linalg.inv(VELO_TO_CAM[:, :3]).T
    return np.hstack([velo, np.full((len(velo), 1), 0.5)]).astype(np.float32)


@pytest.fixture(scope="module")
def object_layout(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, int]:
    """training/{image_2,velodyne,calib}/000008.*: a scan over every 7th pixel of the lower 60 %
    (depth 4-60 m), a point behind the sensor and one above 80 m; returns (root, pixels in the Garg crop)."""
    root = tmp_path_factory.mktemp("object")
    training = root / "training"
    P2 = write_object_calib(training / "calib" / "000008.txt", OBJECT_FX, 0.54)
    (training / "image_2").mkdir()
    cv2.imwrite(str(training / "image_2" / "000008.png"), _picture(1))
    us, vs = np.meshgrid(np.arange(3, W - 3, 7), np.arange(int(0.4 * H), H - 2, 7))
    pixels = np.stack([us.ravel(), vs.ravel()], axis=1).astype(np.float64)
    depth = 4.0 + 56.0 * (pixels[:, 1] - pixels[:, 1].min()) / np.ptp(pixels[:, 1])
    depth[0] = 95.0  # beyond the 80 m cap
    points = scan_through_pixels(P2, pixels, depth)
    behind = np.array([[-10.0, 0.0, 0.0, 0.5]], np.float32)  # x < 0: dropped however it projects
    write_velodyne(training / "velodyne" / "000008.bin", np.vstack([points, behind]))
    rows = (pixels[:, 1] >= int(0.40810811 * H)) & (pixels[:, 1] < int(0.99189189 * H))
    cols = (pixels[:, 0] >= int(0.03594771 * W)) & (pixels[:, 0] < int(0.96405229 * W))
    return root, int(np.sum(rows & cols & (depth <= 80.0)))


def test_object_layout_ground_truth_lands_where_the_frames_calibration_puts_it(object_layout) -> None:
    from undemon.eval.depth_data import object_samples, object_split

    root, _ = object_layout
    assert object_split(root) == ["training/image_2/000008.png"]
    sample = next(object_samples(root, ["training/image_2/000008.png"]))
    assert (sample.fx, sample.width, sample.height) == (OBJECT_FX, W, H)
    assert sample.baseline == pytest.approx(0.54, rel=1e-9)
    assert sample.gt_depth[int(0.4 * H) + 7, 3 + 7 * 5] > 0  # a scan pixel
    assert sample.gt_depth[int(0.4 * H) + 8, 3 + 7 * 5] == 0  # its neighbour below has no point
    v0 = int(0.4 * H)
    vs = np.arange(v0, H - 2, 7)
    expected = 4.0 + 56.0 * (vs - v0) / np.ptp(vs)
    np.testing.assert_allclose(sample.gt_depth[vs[1:], 3 + 7 * 5], expected[1:], rtol=1e-5)
    assert int(np.count_nonzero(sample.gt_depth)) == len(np.arange(3, W - 3, 7)) * len(vs)  # behind: dropped


def test_infer_and_eval_depth_on_the_object_layout(object_layout, tiny_model_dir: Path, tmp_path: Path) -> None:
    root, in_crop = object_layout
    res = run(infer_main, "depth", root / "training" / "image_2" / "000008.png", "--out", tmp_path / "pred",
              "--model", tiny_model_dir)
    assert res.exit_code == 0, res.output
    assert f"calib/000008.txt (fx={OBJECT_FX:.2f}" in res.output, res.output
    res = run(eval_main, "depth", "--data", root, "--split", "object", "--model", tiny_model_dir,
              "--json", tmp_path / "model.json")
    assert res.exit_code == 0, res.output
    assert "1 image, split object, ground truth velodyne" in res.output
    (tmp_path / "split.txt").write_text("training/image_2/000008.png\n")
    res = run(eval_main, "depth", "--data", root, "--split", tmp_path / "split.txt", "--pred", tmp_path / "pred",
              "--json", tmp_path / "folder.json")
    assert res.exit_code == 0, res.output
    model = json.loads((tmp_path / "model.json").read_text())
    folder = json.loads((tmp_path / "folder.json").read_text())
    assert model["crop"] == "garg" and model["max_depth"] == 80.0 and not model["median_scaling"]
    assert model["per_image"][0]["valid_px"] == folder["per_image"][0]["valid_px"] == in_crop
    for key in ("abs_rel", "sq_rel", "rmse", "rmse_log", "d1"):
        assert folder[key] == pytest.approx(model[key], rel=1e-4), key
