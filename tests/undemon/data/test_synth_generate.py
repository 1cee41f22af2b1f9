"""``undemon.data.synth.generate``: layouts, exact file formats, ground truth, determinism, splits."""

from __future__ import annotations

import json
from pathlib import Path

import cv2
import numpy as np
import pytest

from tree_digest import tree_digest
from undemon.atomic import is_temp_file
from undemon.data.synth import generate, split_sequences
from undemon.errors import BadInputError, OutputError
from undemon.formats import (
    camera_from_cam_to_cam,
    camera_from_odometry_calib,
    read_cam_to_cam,
    read_depth_png,
    read_kitti_poses,
    read_odometry_calib,
    read_split,
    read_velo_to_cam,
    read_velodyne,
)

K, N, H, W = 3, 4, 64, 128
DRIVE = "2000_01_01/2000_01_01_drive_{:04d}_sync"


@pytest.fixture(scope="module")
def out(tmp_path_factory) -> Path:
    root = tmp_path_factory.mktemp("synth") / "data"
    calls = []
    summary = generate(root, layout="both", sequences=K, frames=N, height=H, width=W, seed=3,
                       progress=lambda done, total: calls.append((done, total)))
    assert calls == [(i + 1, K * N) for i in range(K * N)]
    assert summary.sequences == K and summary.frames == N and summary.frames_per_second > 0
    assert summary.files == sum(1 for p in root.rglob("*") if p.is_file())
    return root


def test_raw_layout_paths(out: Path) -> None:
    date = out / "2000_01_01"
    assert (date / "calib_cam_to_cam.txt").is_file() and (date / "calib_velo_to_cam.txt").is_file()
    for k in range(K):
        drive = out / DRIVE.format(k)
        for i in range(N):
            for rel in (f"image_02/data/{i:010d}.png", f"image_03/data/{i:010d}.png",
                        f"velodyne_points/data/{i:010d}.bin", f"proj_depth/groundtruth/image_02/{i:010d}.png"):
                assert (drive / rel).is_file(), rel
        assert len((drive / "image_02" / "timestamps.txt").read_text().splitlines()) == N
        assert read_kitti_poses(drive / "poses.txt").shape == (N, 4, 4)
    assert not any(is_temp_file(p) for p in out.rglob("*"))


def test_odometry_layout_paths(out: Path) -> None:
    for k in range(K):
        seq = out / "sequences" / f"{k:02d}"
        for i in range(N):
            for rel in (f"image_2/{i:06d}.png", f"image_3/{i:06d}.png", f"depth_2/{i:06d}.png",
                        f"velodyne/{i:06d}.bin"):
                assert (seq / rel).is_file(), rel
        times = np.loadtxt(seq / "times.txt")
        np.testing.assert_allclose(times, np.arange(N) * 0.1, atol=1e-9)
        poses = read_kitti_poses(out / "poses" / f"{k:02d}.txt")
        np.testing.assert_allclose(poses[0], np.eye(4), atol=1e-12)
        np.testing.assert_allclose(poses, read_kitti_poses(out / DRIVE.format(k) / "poses.txt"))
        # Both layouts hold the same pixels.
        assert (seq / "image_2" / "000002.png").read_bytes() == \
            (out / DRIVE.format(k) / "image_02" / "data" / "0000000002.png").read_bytes()


def test_images_and_calibration_agree(out: Path) -> None:
    img = cv2.imread(str(out / DRIVE.format(0) / "image_02" / "data" / "0000000000.png"), cv2.IMREAD_UNCHANGED)
    assert img.shape == (H, W, 3) and img.dtype == np.uint8
    cam, baseline = camera_from_cam_to_cam(out / "2000_01_01" / "calib_cam_to_cam.txt")
    assert (cam.width, cam.height) == (W, H)
    assert cam.fx == pytest.approx(721.5377 * W / 1242) and cam.fy == pytest.approx(721.5377 * H / 375)
    assert baseline == pytest.approx(0.54)
    cam_o, baseline_o = camera_from_odometry_calib(out / "sequences" / "00" / "calib.txt", W, H)
    assert cam_o.fx == pytest.approx(cam.fx) and baseline_o == pytest.approx(0.54)
    c2c = read_cam_to_cam(out / "2000_01_01" / "calib_cam_to_cam.txt")
    np.testing.assert_allclose(c2c["R_rect_00"], np.eye(3))
    odo = read_odometry_calib(out / "sequences" / "00" / "calib.txt")
    np.testing.assert_allclose(odo["Tr"], read_velo_to_cam(out / "2000_01_01" / "calib_velo_to_cam.txt")[:3],
                               atol=1e-12)
    np.testing.assert_allclose(odo["P0"], odo["P2"])


@pytest.mark.parametrize("k, i", [(0, 0), (1, 2), (2, 3)])
def test_velodyne_projects_onto_depth(out: Path, k: int, i: int) -> None:
    """P_rect_02 @ R_rect_00 @ Tr_velo_to_cam maps each point onto its pixel, at the rendered depth."""
    drive = out / DRIVE.format(k)
    c2c = read_cam_to_cam(out / "2000_01_01" / "calib_cam_to_cam.txt")
    Tr = read_velo_to_cam(out / "2000_01_01" / "calib_velo_to_cam.txt")
    pts = read_velodyne(drive / "velodyne_points" / "data" / f"{i:010d}.bin")
    depth = read_depth_png(drive / "proj_depth" / "groundtruth" / "image_02" / f"{i:010d}.png")
    assert 0.02 * H * W < len(pts) < 0.15 * H * W
    assert np.all(pts[:, 0] > 0)  # in front of the velodyne (x forward)
    assert np.all((pts[:, 3] >= 0) & (pts[:, 3] <= 1))
    R_rect = np.eye(4)
    R_rect[:3, :3] = c2c["R_rect_00"]
    proj = c2c["P_rect_02"] @ R_rect @ Tr @ np.c_[pts[:, :3], np.ones(len(pts))].T
    z = proj[2]
    u, v = proj[0] / z, proj[1] / z
    col, row = np.round(u).astype(int), np.round(v).astype(int)
    assert np.abs(u - col).max() < 0.01 and np.abs(v - row).max() < 0.01  # pixel centres
    assert np.all((col >= 0) & (col < W) & (row >= 0) & (row < H))
    gt = depth[row, col]
    stored = gt > 0
    assert stored.mean() > 0.99
    np.testing.assert_allclose(z[stored], gt[stored], rtol=0.01)
    # The same holds with the odometry calib.txt (P2 and Tr of camera 0 == camera 2).
    odo = read_odometry_calib(out / "sequences" / f"{k:02d}" / "calib.txt")
    Tr4 = np.eye(4)
    Tr4[:3] = odo["Tr"]
    np.testing.assert_allclose(odo["P2"] @ Tr4 @ np.c_[pts[:, :3], np.ones(len(pts))].T, proj, rtol=1e-6, atol=1e-6)


def test_depth_png_is_dense_with_sky_invalid(out: Path) -> None:
    depth = read_depth_png(out / "sequences" / "01" / "depth_2" / "000001.png")
    assert depth.shape == (H, W)
    valid = depth > 0
    assert valid.mean() > 0.7
    assert np.all(depth[valid] >= 0.5) and np.all(depth[valid] <= 255.0)
    # Bottom rows see the road close by; depth grows towards the horizon.
    assert np.median(depth[-1][valid[-1]]) < np.median(depth[H // 2][valid[H // 2]])


def test_poses_per_frame_motion(out: Path) -> None:
    for k in range(K):
        poses = read_kitti_poses(out / "poses" / f"{k:02d}.txt")
        step = np.linalg.norm(np.diff(poses[:, :3, 3], axis=0), axis=1)
        assert np.all((step >= 0.0) & (step < 2.0 + 1e-6))


def test_split_files(out: Path) -> None:
    roles = split_sequences(K)
    assert roles == {"train": [0], "val": [1], "test": [2]}
    train = read_split(out / "splits" / "train_files.txt")
    assert train == [(DRIVE.format(0), i, "l") for i in range(1, N - 1)]
    test = read_split(out / "splits" / "test_files.txt")
    assert [e.frame for e in test] == list(range(N)) and {e.folder for e in test} == {DRIVE.format(2)}
    for e in train + test:
        assert (out / e.raw_image_path).is_file()
    odom_val = read_split(out / "splits" / "odom_val_files.txt")
    assert odom_val == [("01", i, "l") for i in range(1, N - 1)]
    assert (out / "splits" / "train_files.txt").read_text().splitlines()[0] == f"{DRIVE.format(0)} 1 l"
    info = json.loads((out / "synth.json").read_text())
    assert info["seed"] == 3 and info["splits"]["test"] == [DRIVE.format(2)]


def test_split_roles_small_counts() -> None:
    assert split_sequences(1) == {"train": [0], "val": [0], "test": [0]}
    assert split_sequences(2) == {"train": [0], "val": [1], "test": [1]}
    assert split_sequences(5) == {"train": [0, 1, 2], "val": [3], "test": [4]}


def test_deterministic_by_seed(out: Path, tmp_path: Path) -> None:
    """Same seed: same bytes (also with 2 worker processes, and a shorter drive is a prefix)."""
    again = tmp_path / "again"
    generate(again, layout="both", sequences=K, frames=N, height=H, width=W, seed=3)
    assert tree_digest(again) == tree_digest(out)
    parallel = tmp_path / "parallel"
    generate(parallel, layout="odometry", sequences=1, frames=3, height=H, width=W, seed=3, workers=2)
    odometry = {k: v for k, v in tree_digest(out).items() if k.startswith("sequences/00/")}
    assert {k: v for k, v in tree_digest(parallel).items() if k.startswith("sequences/00/image")} == \
        {k: v for k, v in odometry.items() if k.startswith("sequences/00/image") and int(k[-10:-4]) < 3}
    other = tmp_path / "other"
    generate(other, layout="raw", sequences=1, frames=2, height=H, width=W, seed=4)
    rel = f"{DRIVE.format(0)}/image_02/data/0000000001.png"
    assert (other / rel).read_bytes() != (out / rel).read_bytes()


def test_single_layouts(tmp_path: Path) -> None:
    generate(tmp_path / "raw", layout="raw", sequences=1, frames=2, height=32, width=64, seed=0)
    assert (tmp_path / "raw" / "2000_01_01").is_dir() and not (tmp_path / "raw" / "sequences").exists()
    assert sorted(p.name for p in (tmp_path / "raw" / "splits").iterdir()) == [
        "test_files.txt", "train_files.txt", "val_files.txt"]
    generate(tmp_path / "odo", layout="odometry", sequences=1, frames=2, height=32, width=64, seed=0)
    assert (tmp_path / "odo" / "sequences" / "00" / "image_3" / "000001.png").is_file()
    assert not (tmp_path / "odo" / "2000_01_01").exists()
    assert (tmp_path / "odo" / "splits" / "odom_train_files.txt").is_file()


def test_bad_arguments_and_outputs(tmp_path: Path) -> None:
    with pytest.raises(BadInputError, match="layout"):
        generate(tmp_path / "a", layout="kitti")
    with pytest.raises(BadInputError, match="frames"):
        generate(tmp_path / "a", frames=0)
    a_file = tmp_path / "file"
    a_file.write_text("x")
    with pytest.raises(BadInputError, match="existing file"):
        generate(a_file, frames=1, height=16, width=32)
    with pytest.raises(OutputError, match="cannot create"):
        generate(a_file / "sub", frames=1, height=16, width=32)
