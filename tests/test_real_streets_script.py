"""benchmarks/real_streets.py on a small synthetic folder in the real_kitti layout: its breakdowns
partition the scored pixels, its figures are undemon.eval's on the same maps, and one run writes a
new folder and refuses to write into an existing one."""

from __future__ import annotations

import importlib.util
import json
import sys
from pathlib import Path

import cv2
import numpy as np
import pytest

from undemon.eval.depth_metrics import DEPTH_METRIC_KEYS, evaluate_depth_map, evaluate_depth_maps
from undemon.formats import write_disparity_png, write_kitti_poses, write_velodyne

ROOT = Path(__file__).resolve().parents[1]
H, W, F, CX, CY = 120, 400, 230.0, 200.0, 55.0  # image size and intrinsics (pixels)


def _script():  # the module
    spec = importlib.util.spec_from_file_location("real_streets", ROOT / "benchmarks" / "real_streets.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # its dataclasses look their module up
    spec.loader.exec_module(module)
    return module


def _row(name: str, m: np.ndarray) -> str:
    return f"{name}: " + " ".join(f"{v:.12e}" for v in m.ravel())


def _scene(rng: np.random.Generator) -> np.ndarray:
    """LiDAR points (x forward, y left, z up; metres): a ground plane, a wall at 30 m, a car-like
    block at 8 m and a thin pole at 6 m."""
    ground = np.stack([rng.uniform(3, 40, 20000), rng.uniform(-15, 15, 20000), np.full(20000, -1.7)], 1)
    wall = np.stack([np.full(15000, 30.0), rng.uniform(-30, 30, 15000), rng.uniform(-1.7, 6, 15000)], 1)
    car = np.stack([rng.uniform(8.0, 8.2, 3000), rng.uniform(2.0, 3.8, 3000), rng.uniform(-1.7, -0.2, 3000)], 1)
    pole = np.stack([np.full(1500, 6.0), rng.uniform(-1.05, -0.95, 1500), rng.uniform(-1.7, 3, 1500)], 1)
    xyz = np.concatenate([ground, wall, car, pole])
    return np.concatenate([xyz, np.zeros((len(xyz), 1))], 1).astype(np.float32)


def _object_folder(folder: Path, frames: int = 2) -> None:
    rng = np.random.default_rng(0)
    for sub in ("image_2", "velodyne", "calib", "label_2"):
        (folder / sub).mkdir(parents=True)
    P2 = np.array([[F, 0, CX, 0], [0, F, CY, 0], [0, 0, 1, 0]])
    P3 = P2.copy()
    P3[0, 3] = -F * 0.54
    tr = np.array([[0, -1, 0, 0], [0, 0, -1, 0], [1, 0, 0, 0]], float)
    for i in range(frames):
        name = f"{i:06d}"
        cv2.imwrite(str(folder / "image_2" / f"{name}.png"), rng.integers(0, 255, (H, W, 3), dtype=np.uint8))
        write_velodyne(folder / "velodyne" / f"{name}.bin", _scene(rng))
        lines = [_row(k, m) for k, m in (("P0", P2), ("P1", P3), ("P2", P2), ("P3", P3), ("R0_rect", np.eye(3)),
                                         ("Tr_velo_to_cam", tr), ("Tr_imu_to_velo", tr))]
        (folder / "calib" / f"{name}.txt").write_text("\n".join(lines) + "\n")
        if i == 0:  # frame 1 has no labels: its non-thin pixels are 'rest (unlabelled frame)'
            # the block: camera x -3.8..-2.0 m at z 8 m -> u = 200 + 230 x / z; rows from y 0.2..1.7 m
            car = "Car 0.00 0 0.0 90.0 60.0 145.0 104.0 1.5 1.8 4.0 -2.9 1.7 9.5 0.0"
            people = "Pedestrian 0.00 0 0.0 300.0 40.0 320.0 100.0 1.7 0.6 0.8 4.0 1.7 25.0 0.0"
            (folder / "label_2" / f"{name}.txt").write_text(f"{car}\n{people}\nDontCare -1 -1 -10 1 1 5 5 -1 -1 -1 "
                                                            "-1000 -1000 -1000 -10\n")


def _stereo_folder(folder: Path) -> None:
    for sub in ("calib", "disp_occ", "colored_0", "image_0"):
        (folder / sub).mkdir(parents=True)
    P0 = np.array([[F, 0, CX, 0], [0, F, CY, 0], [0, 0, 1, 0]])
    P1 = P0.copy()
    P1[0, 3] = -F * 0.54
    (folder / "calib" / "000070.txt").write_text("\n".join(_row(k, m) for k, m in
                                                           (("P0", P0), ("P1", P1), ("P2", P0), ("P3", P1))) + "\n")
    disp = np.tile(np.linspace(2.0, 40.0, H, dtype=np.float32)[:, None], (1, W))
    disp[: H // 3] = 0  # no ground truth at the top
    write_disparity_png(folder / "disp_occ" / "000070_10.png", disp)
    rng = np.random.default_rng(1)
    cv2.imwrite(str(folder / "colored_0" / "000070_10.png"), rng.integers(0, 255, (H, W, 3), dtype=np.uint8))
    cv2.imwrite(str(folder / "image_0" / "000070_10.png"), rng.integers(0, 255, (H, W), dtype=np.uint8))


def _drive_folder(folder: Path, n: int = 6) -> None:
    (folder / "image_0").mkdir(parents=True)
    rng = np.random.default_rng(2)
    for i in range(n):
        cv2.imwrite(str(folder / "image_0" / f"{i:06d}.png"), rng.integers(0, 255, (H, W), dtype=np.uint8))
    poses = np.repeat(np.eye(4)[None], n, axis=0)
    poses[:, 2, 3] = np.arange(n) * 1.0
    write_kitti_poses(folder / "poses.txt", poses)


@pytest.fixture(scope="module")
def rs():  # the script module
    return _script()


def test_breakdowns_partition_the_scored_pixels(rs, tmp_path: Path) -> None:
    _object_folder(tmp_path)
    frames = rs.load_object_frames(tmp_path)
    assert [f.name for f in frames] == ["000000", "000001"] and frames[1].labels is None
    for f in frames:
        valid = rs.valid_mask(f.gt)
        assert valid.sum() > 1000
        for group, regions in rs.breakdown_masks(f).items():
            count = np.sum([m.astype(int) for m in regions.values()], axis=0)
            assert np.array_equal(count, valid.astype(int)), group  # disjoint and covering
    content = rs.breakdown_masks(frames[0])["content"]
    assert content["vehicles near (z < 20 m)"].sum() > 20 and content["thin structure"].sum() > 5
    assert content["rest (unlabelled frame)"].sum() == 0
    assert rs.breakdown_masks(frames[1])["content"]["rest"].sum() == 0
    thin_rows, thin_cols = np.nonzero(content["thin structure"])
    assert np.all(np.abs(frames[0].gt[thin_rows, thin_cols] - 6.0) < 0.5)  # the pole, nothing else


def test_figures_are_undemon_evals(rs, tmp_path: Path) -> None:
    _object_folder(tmp_path)
    frames = rs.load_object_frames(tmp_path)
    rng = np.random.default_rng(3)
    preds = [(f.gt * rng.uniform(0.7, 1.4, f.gt.shape) + 5.0 * (f.gt == 0)).astype(np.float32) for f in frames]
    preds[0][10:20, 50:200] = np.nan  # no depth: counted as 80 m
    out = rs.score_method(frames, preds)
    for ms, tag in ((False, ""), (True, "_median_scaled")):
        mean, per = evaluate_depth_maps([f.gt for f in frames], preds, crop="garg", median_scaling=ms)
        for k in DEPTH_METRIC_KEYS:
            assert out["mean" + tag][k] == pytest.approx(mean[k], rel=1e-9)
            for f, m in zip(frames, per):
                assert out["per_frame"][f.name]["metric" + tag][k] == pytest.approx(m[k], rel=1e-9)
    one = rs.region_metrics([frames[0].gt], [preds[0]], [rs.valid_mask(frames[0].gt)])
    ref = evaluate_depth_map(frames[0].gt, preds[0])
    for k in ("abs_rel", "sq_rel", "rmse", "d1"):
        assert one[k] == pytest.approx(ref[k], rel=1e-6)
    total = out["pooled"]["abs_rel_sum"]
    for group, regions in out["breakdown"].items():
        assert sum(r["abs_rel_sum"] for r in regions.values()) == pytest.approx(total, rel=1e-6), group
        assert sum(r["pixels"] for r in regions.values()) == out["pooled"]["pixels"]


def test_one_run_writes_a_new_folder_and_never_into_an_old_one(rs, tmp_path: Path, capsys) -> None:
    data = tmp_path / "real"
    _object_folder(data / "object_training")
    _stereo_folder(data / "stereo2012")
    _drive_folder(data / "odometry_grey_0x")
    npz = tmp_path / "row_mean.npz"
    np.savez(npz, depth=np.tile(np.linspace(30.0, 4.0, 16, dtype=np.float32)[:, None], (1, 32))[None])
    out = tmp_path / "run"
    argv = ["--data", str(data), "--out", str(out), "--row-mean", str(npz), "--constant-depth", "12"]
    assert rs.main(argv) == 0
    names = {p.name for p in out.iterdir()}
    assert {"frame_000000.png", "frame_000001.png", "stereo_colour.png", "stereo_grey.png", "drive_trajectory.png",
            "summary.md", "figures.json"} <= names and any(n.startswith("run-") for n in names)
    figures = json.loads((out / "figures.json").read_text())
    assert set(figures["object"]) == {"model", "row mean", "constant"}
    assert figures["drive"]["metrics"]["standing still"]["length_ratio"] == 0.0
    run_text = next(out.glob("run-*.txt")).read_text()
    assert "--data REAL_KITTI" in run_text and str(data) not in run_text
    capsys.readouterr()
    assert rs.main(argv) == 3  # the folder exists: refused, untouched
    assert "error: " in capsys.readouterr().err
    assert rs.main(["--data", str(tmp_path / "none"), "--out", str(tmp_path / "x")]) == 2
