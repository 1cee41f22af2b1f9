"""runtime/pose_sinks.py: the sinks of a sequence's motion, fed poses that come frames after their
frames, as the pose network's windows and the pipelined geometric steps give them."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from undemon.camera import Camera
from undemon.formats.poses import read_kitti_poses
from undemon.runtime.depth import depth_from_disparity
from undemon.runtime.estimators import IndexedPose, MotionResult
from undemon.runtime.intrinsics import InputCamera
from undemon.runtime.pose_sinks import DepthOf, FrameNames, MapOptions, MapSink, PoseFiles, Trajectory
from undemon.runtime.sinks import NpySink
from undemon.runtime.sources import Frame

CAM = Camera(50.0, 50.0, 31.5, 15.5, 64, 32, source="test camera")
RULE_CAMERA = InputCamera(None, None, None, CAM)


def _frame(i: int, stamp: float | None = None, video: bool = False) -> Frame:
    image = np.full((32, 64, 3), 40 + i, np.uint8)
    return Frame(f"f{i}", Path(f"f{i}.png"), i, RULE_CAMERA, stamp, image, video_frame=video)


def _pose(x: float) -> np.ndarray:
    pose = np.eye(4)
    pose[0, 3] = x
    return pose


def _late(i: int, lag: int) -> MotionResult:
    """Frame i's result carrying the pose of frame i - lag (a pose one window behind)."""
    return MotionResult(None, [IndexedPose(i - lag, _pose(i - lag))] if i >= lag else [])


def test_pose_files_give_each_pose_its_own_frames_timestamp(tmp_path: Path) -> None:
    kitti, tum = tmp_path / "k.txt", tmp_path / "t.txt"
    sink = PoseFiles(kitti, tum)
    for i in range(4):
        sink.write(_frame(i, stamp=100.0 + 0.5 * i), _late(i, 2))
    assert not kitti.exists()  # .partial until the run completes
    sink.end(MotionResult(None, [IndexedPose(2, _pose(2)), IndexedPose(3, _pose(3))]))
    sink.close()
    np.testing.assert_allclose(read_kitti_poses(kitti), np.stack([_pose(i) for i in range(4)]))
    stamps = [float(line.split()[0]) for line in tum.read_text().splitlines()]
    assert stamps == [100.0, 100.5, 101.0, 101.5]


def test_pose_files_without_timestamps_count_frames_at_10_hz(tmp_path: Path) -> None:
    sink = PoseFiles(tmp_path / "k.txt", tmp_path / "t.txt")
    for i in range(3):
        sink.write(_frame(i), _late(i, 0))
    sink.end(None)
    assert [float(line.split()[0]) for line in (tmp_path / "t.txt").read_text().splitlines()] == [0.0, 0.1, 0.2]


def test_a_run_that_stops_keeps_its_poses_as_partial_and_says_where(tmp_path: Path) -> None:
    lines: list[str] = []
    sink = PoseFiles(tmp_path / "k.txt", tmp_path / "t.txt", log=lines.append)
    for i in range(3):
        sink.write(_frame(i), _late(i, 1))
    sink.close()  # no end: an error or Ctrl-C
    assert not (tmp_path / "k.txt").exists()
    assert len(read_kitti_poses(tmp_path / "k.txt.partial")) == 2
    assert lines == [f"stopped early: the poses of the first 2 frames are in {tmp_path / 'k.txt.partial'} and "
                     "t.txt.partial (.partial: not the whole sequence)"]


def test_trajectory_collects_the_poses_and_plots_only_a_complete_run(tmp_path: Path) -> None:
    plot = tmp_path / "trajectory.png"
    traj = Trajectory(plot, title="drive")
    for i in range(3):
        traj.write(_frame(i), _late(i, 1))
    traj.close()
    assert len(traj.poses) == 2 and not plot.exists()
    traj.end(MotionResult(None, [IndexedPose(2, _pose(2))]))
    assert traj.path_length_m == pytest.approx(2.0) and plot.stat().st_size > 0


def test_the_map_fuses_each_frames_points_at_its_pose_when_it_comes(tmp_path: Path) -> None:
    depth = depth_from_disparity(np.full((32, 64), 0.2, np.float32), CAM, 0.5)  # 0.5 * 50 / (0.2 * 64) m
    options = MapOptions(tmp_path / "map.ply", voxel_m=0.05, stride=8)
    sink = MapSink(options)
    sink.write(_frame(0), MotionResult(depth, []))
    assert len(sink.voxels) == 0  # no pose yet: nothing fused
    sink.write(_frame(1), MotionResult(depth, [IndexedPose(0, _pose(0.0))]))
    one = len(sink.voxels)
    sink.end(MotionResult(None, [IndexedPose(1, _pose(10.0))]))  # 10 m to the right: new voxels
    assert one > 0 and len(sink.voxels) == 2 * one
    header = options.path.read_bytes()[:200].decode("ascii", "replace")
    assert f"element vertex {2 * one}" in header


def test_depth_of_names_video_frames_by_number(tmp_path: Path) -> None:
    depth = depth_from_disparity(np.full((32, 64), 0.2, np.float32), CAM, 0.5)
    sink = DepthOf([NpySink(tmp_path)])
    sink.write(_frame(3, video=True), MotionResult(depth, []))
    sink.write(_frame(4), MotionResult(depth, []))
    sink.write(_frame(5), MotionResult(None, []))  # no depth asked for: nothing written
    sink.end(None)
    sink.close()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["000003_depth.npy", "f4_depth.npy"]
    np.testing.assert_allclose(np.load(tmp_path / "f4_depth.npy"), depth.depth_m)


def test_frame_names_follow_the_frames() -> None:
    names = FrameNames()
    names.write(_frame(0), MotionResult())
    names.write(_frame(7, video=True), MotionResult())
    assert names.names == ["f0", "000007"]
