"""KITTI / TUM trajectory files and rotation <-> quaternion conversions."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from undemon.errors import BadInputError
from undemon.formats import (
    format_kitti_pose_line,
    quaternion_to_rotation,
    read_kitti_poses,
    read_tum,
    rotation_to_quaternion,
    write_kitti_poses,
    write_tum,
)


def _random_rotations(n: int, rng: np.random.Generator) -> np.ndarray:
    q, _ = np.linalg.qr(rng.normal(size=(n, 3, 3)))
    return q * np.sign(np.linalg.det(q))[:, None, None]


def _random_poses(n: int, seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    poses = np.tile(np.eye(4), (n, 1, 1))
    poses[:, :3, :3] = _random_rotations(n, rng)
    poses[:, :3, 3] = rng.normal(scale=50.0, size=(n, 3))
    return poses


def test_kitti_poses_round_trip(tmp_path: Path) -> None:
    poses = _random_poses(20)
    path = tmp_path / "poses" / "00.txt"
    write_kitti_poses(path, poses)
    lines = path.read_text().splitlines()
    assert len(lines) == 20 and all(len(line.split()) == 12 for line in lines)
    back = read_kitti_poses(path)
    assert back.shape == (20, 4, 4) and back.dtype == np.float64
    np.testing.assert_allclose(back, poses, rtol=1e-8, atol=1e-9)
    write_kitti_poses(tmp_path / "34.txt", poses[:, :3, :])
    np.testing.assert_allclose(read_kitti_poses(tmp_path / "34.txt"), poses, rtol=1e-8, atol=1e-9)


def test_format_kitti_pose_line_is_row_major() -> None:
    pose = np.arange(16, dtype=float).reshape(4, 4)
    values = [float(v) for v in format_kitti_pose_line(pose).split()]
    assert values == list(range(12))
    assert "\n" not in format_kitti_pose_line(pose)


def test_kitti_poses_errors(tmp_path: Path) -> None:
    bad = tmp_path / "bad.txt"
    bad.write_text("1 0 0 0 0 1 0 0 0 0 1 0\n1 0 0 0 0 1 0 0 0 0 1\n")
    with pytest.raises(BadInputError, match=r"bad.txt: line 2: 11 numbers"):
        read_kitti_poses(bad)
    bad.write_text("1 0 0 0 0 1 0 0 0 0 1 zero\n")
    with pytest.raises(BadInputError, match="not a number"):
        read_kitti_poses(bad)
    bad.write_text("\n")
    with pytest.raises(BadInputError, match="no poses"):
        read_kitti_poses(bad)
    with pytest.raises(BadInputError, match="shape"):
        write_kitti_poses(tmp_path / "x.txt", np.zeros((3, 2, 4)))


def test_tum_round_trip(tmp_path: Path) -> None:
    poses = _random_poses(15, seed=1)
    t = np.arange(15) * 0.1 + 1000.0
    path = tmp_path / "traj.tum"
    write_tum(path, t, poses)
    first = path.read_text().splitlines()[0].split()
    assert len(first) == 8 and float(first[-1]) >= 0  # qw >= 0
    t2, back = read_tum(path)
    np.testing.assert_allclose(t2, t, atol=1e-9)
    np.testing.assert_allclose(back, poses, atol=1e-8)


def test_tum_comments_and_errors(tmp_path: Path) -> None:
    path = tmp_path / "t.txt"
    path.write_text("# timestamp tx ty tz qx qy qz qw\n0.5 1 2 3 0 0 0 2\n")
    t, poses = read_tum(path)
    assert t.tolist() == [0.5]
    np.testing.assert_allclose(poses[0], [[1, 0, 0, 1], [0, 1, 0, 2], [0, 0, 1, 3], [0, 0, 0, 1]])
    path.write_text("0.5 1 2 3 0 0 0\n")
    with pytest.raises(BadInputError, match="expected 8"):
        read_tum(path)
    path.write_text("0.5 1 2 3 0 0 0 0\n")
    with pytest.raises(BadInputError, match="zero norm"):
        read_tum(path)
    with pytest.raises(BadInputError, match="timestamps"):
        write_tum(tmp_path / "w.txt", [0.0, 1.0], _random_poses(3))


def test_quaternion_known_rotation() -> None:
    c, s = np.cos(np.pi / 2), np.sin(np.pi / 2)
    Rz = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])
    np.testing.assert_allclose(rotation_to_quaternion(Rz), [0, 0, np.sqrt(0.5), np.sqrt(0.5)], atol=1e-12)
    np.testing.assert_allclose(quaternion_to_rotation([0, 0, 1, 1]), Rz, atol=1e-12)


def test_quaternion_round_trip_including_half_turns() -> None:
    rng = np.random.default_rng(5)
    rots = list(_random_rotations(200, rng))
    for axis in np.eye(3):  # 180-degree turns: trace = -1, where naive formulas fail
        rots.append(2 * np.outer(axis, axis) - np.eye(3))
    rots.append(2 * np.outer([0.6, 0.8, 0], [0.6, 0.8, 0]) - np.eye(3))
    R = np.stack(rots)
    q = rotation_to_quaternion(R)
    assert q.shape == (len(rots), 4)
    np.testing.assert_allclose(np.linalg.norm(q, axis=1), 1.0, atol=1e-12)
    assert np.all(q[:, 3] >= 0)
    np.testing.assert_allclose(quaternion_to_rotation(q), R, atol=1e-10)
