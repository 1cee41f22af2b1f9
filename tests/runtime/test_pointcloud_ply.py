"""Back-projection, binary PLY written and parsed back, the bounded voxel map."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from undemon.camera import Camera
from undemon.runtime.pointcloud import VoxelMap, depth_to_points, write_ply


def read_ply(path: Path) -> tuple[np.ndarray, np.ndarray]:
    data = path.read_bytes()
    head, _, body = data.partition(b"end_header\n")
    lines = head.decode("ascii").splitlines()
    assert lines[0] == "ply" and lines[1] == "format binary_little_endian 1.0"
    n = int(next(line for line in lines if line.startswith("element vertex")).split()[-1])
    rec = np.frombuffer(body, dtype=[("x", "<f4"), ("y", "<f4"), ("z", "<f4"), ("r", "u1"), ("g", "u1"), ("b", "u1")])
    assert len(rec) == n
    return np.stack([rec["x"], rec["y"], rec["z"]], 1), np.stack([rec["r"], rec["g"], rec["b"]], 1)


def test_back_projection_and_ply_round_trip(tmp_path: Path) -> None:
    cam = Camera(100.0, 50.0, 2.0, 1.0, 4, 3)
    depth = np.full((3, 4), 2.0, np.float32)
    depth[0, 0] = np.nan
    rgb = np.arange(36, dtype=np.uint8).reshape(3, 4, 3)
    xyz, colours = depth_to_points(depth, cam, rgb)
    assert len(xyz) == 11
    # pixel (u=3, v=2) at depth 2: X = (3 - 2) * 2 / 100, Y = (2 - 1) * 2 / 50
    np.testing.assert_allclose(xyz[-1], [0.02, 0.04, 2.0], rtol=1e-6)
    np.testing.assert_array_equal(colours[-1], rgb[2, 3])
    write_ply(tmp_path / "c.ply", xyz, colours)
    back_xyz, back_rgb = read_ply(tmp_path / "c.ply")
    np.testing.assert_array_equal(back_xyz, xyz)
    np.testing.assert_array_equal(back_rgb, colours)


def test_voxel_map_means_and_cap() -> None:
    vm = VoxelMap(1.0, max_voxels=2)
    vm.add(np.array([[0.1, 0.1, 0.1], [0.3, 0.5, 0.7]]), np.array([[0, 0, 0], [100, 100, 100]], np.uint8))
    vm.add(np.array([[0.2, 0.3, 0.4], [5.5, 0.0, 0.0]]), np.array([[50, 50, 50], [9, 9, 9]], np.uint8))
    xyz, rgb = vm.points()
    assert len(vm) == 2 and vm.dropped == 0
    i = int(np.argmin(xyz[:, 0]))
    np.testing.assert_allclose(xyz[i], [0.2, 0.3, 0.4])  # mean of the three points in voxel (0, 0, 0)
    assert rgb[i].tolist() == [50, 50, 50]
    vm.add(np.array([[9.0, 9.0, 9.0], [0.5, 0.5, 0.5]]), np.zeros((2, 3), np.uint8))  # a third voxel: capped
    assert len(vm) == 2 and vm.dropped == 1
