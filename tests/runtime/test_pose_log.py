"""Incremental pose files: readable while running, renamed at the end, kept on interruption."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from undemon.formats import read_kitti_poses, read_tum
from undemon.runtime.pose_log import PoseLog
from undemon.runtime.transforms import pose_vec_to_mat


def test_partial_files_readable_then_renamed(tmp_path: Path) -> None:
    poses = pose_vec_to_mat(np.random.default_rng(0).normal(size=(5, 6)))
    log = PoseLog(tmp_path / "k.txt", tmp_path / "t.txt")
    for i, p in enumerate(poses[:3]):
        log.append(p, i / 10)
    mid = read_kitti_poses(tmp_path / "k.txt.partial")  # what a killed run leaves is readable
    np.testing.assert_allclose(mid, poses[:3], atol=1e-8)
    assert not (tmp_path / "k.txt").exists()
    for i, p in enumerate(poses[3:], start=3):
        log.append(p, i / 10)
    log.close()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["k.txt", "t.txt"]
    np.testing.assert_allclose(read_kitti_poses(tmp_path / "k.txt"), poses, atol=1e-8)
    stamps, tum = read_tum(tmp_path / "t.txt")
    np.testing.assert_allclose(stamps, np.arange(5) / 10)
    np.testing.assert_allclose(tum, poses, atol=1e-8)


def test_interruption_keeps_the_poses_so_far_under_the_partial_names(tmp_path: Path) -> None:
    """A run that stopped early must not look complete: its files keep the .partial names."""
    with pytest.raises(KeyboardInterrupt):
        with PoseLog(tmp_path / "k.txt", tmp_path / "t.txt") as log:
            log.append(np.eye(4), 0.0)
            log.append(np.eye(4), 0.1)
            raise KeyboardInterrupt
    assert len(read_kitti_poses(tmp_path / "k.txt.partial")) == 2
    assert len(read_tum(tmp_path / "t.txt.partial")[0]) == 2
    assert sorted(p.name for p in tmp_path.iterdir()) == ["k.txt.partial", "t.txt.partial"]


def test_no_file_and_no_folder_before_the_first_pose(tmp_path: Path) -> None:
    out = tmp_path / "run"
    with pytest.raises(ValueError):
        with PoseLog(out / "k.txt", out / "t.txt"):
            raise ValueError("the first frame was bad")
    assert not out.exists()
