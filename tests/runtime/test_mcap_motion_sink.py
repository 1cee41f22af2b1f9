"""runtime/mcap_motion_sink.py: a sequence's motion as one ROS 2 MCAP file, read back with mcap and
mcap-ros2-support: poses that come frames after their frame keep that frame's stamp and frame_id,
the path so far (thinned past MAX_PATH_POSES), the depth and the packed-RGB point cloud; atomic."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("rosbags")
pytest.importorskip("mcap_ros2")

from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory

from undemon.atomic import is_temp_file
from undemon.camera import Camera
from undemon.formats.poses import quaternion_to_rotation
from undemon.runtime.bag import BagFrame
from undemon.runtime.depth import DepthResult
from undemon.runtime.estimators import IndexedPose, MotionResult
from undemon.runtime.mcap_motion_sink import (
    MAX_PATH_POSES,
    ODOM_TOPIC,
    PATH_TOPIC,
    POINTS_TOPIC,
    TF_TOPIC,
    McapMotionSink,
    path_indices,
)
from undemon.runtime.mcap_sink import CAMERA_INFO_TOPIC, DEPTH_TOPIC
from undemon.runtime.pointcloud import depth_to_points
from undemon.runtime.sources import Frame

CAMERA = Camera(200.0, 198.0, 127.0, 64.0, 32, 16, source="test")
STAMP0 = 1_767_225_600_123_456_789


def _pose(i: int) -> np.ndarray:
    a = 0.1 * i
    pose = np.eye(4)
    pose[:3, :3] = [[np.cos(a), 0, np.sin(a)], [0, 1, 0], [-np.sin(a), 0, np.cos(a)]]
    pose[:3, 3] = [0.5 * i, -0.1 * i, 2.0 * i]
    return pose


def _frame(i: int) -> BagFrame:
    image = np.random.default_rng(i).integers(0, 256, (16, 32, 3), dtype=np.uint8)
    return BagFrame(f"b_{i:06d}", Path("b"), i, None, timestamp=None, image=image, video_frame=True,
                    stamp_ns=STAMP0 + i * 50_000_000, frame_id="cam_left")


def _depth(i: int) -> DepthResult:
    depth = np.random.default_rng(10 + i).uniform(1.0, 30.0, (16, 32)).astype(np.float32)
    depth[:2, :4] = np.nan
    return DepthResult(1.0 / depth, depth, CAMERA, 0.54)


def read(path: Path) -> dict[str, list]:
    """topic -> [(schema name, log time, decoded message)] in file order."""
    out: dict[str, list] = {}
    with open(path, "rb") as handle:
        reader = make_reader(handle, decoder_factories=[DecoderFactory()])
        for schema, channel, message, decoded in reader.iter_decoded_messages(log_time_order=False):
            out.setdefault(channel.topic, []).append((schema.name, message.log_time, decoded))
    return out


def _matrix(pose) -> np.ndarray:
    m = np.eye(4)
    m[:3, :3] = quaternion_to_rotation(np.array([pose.orientation.x, pose.orientation.y, pose.orientation.z,
                                                 pose.orientation.w]))
    m[:3, 3] = [pose.position.x, pose.position.y, pose.position.z]
    return m


def test_late_poses_keep_their_frames_stamps_and_every_message_reads_back(tmp_path: Path) -> None:
    path = tmp_path / "out" / "motion.mcap"
    sink = McapMotionSink(path, depth=True, points_stride=2)
    # the poses of frames 0 and 1 come with frame 2, frame 2's with 3, frame 3's at the end
    arrivals = {0: [], 1: [], 2: [0, 1], 3: [2]}
    for i in range(4):
        sink.write(_frame(i), MotionResult(_depth(i), [IndexedPose(j, _pose(j)) for j in arrivals[i]]))
    assert not path.exists()
    sink.end(MotionResult(None, [IndexedPose(3, _pose(3))]))
    sink.close()
    assert not [p for p in tmp_path.rglob("*") if is_temp_file(p)]
    got = read(path)
    stamps = [STAMP0 + i * 50_000_000 for i in range(4)]
    types = {TF_TOPIC: "tf2_msgs/msg/TFMessage", ODOM_TOPIC: "nav_msgs/msg/Odometry", PATH_TOPIC: "nav_msgs/msg/Path",
             DEPTH_TOPIC: "sensor_msgs/msg/Image", CAMERA_INFO_TOPIC: "sensor_msgs/msg/CameraInfo",
             POINTS_TOPIC: "sensor_msgs/msg/PointCloud2"}
    assert set(got) == set(types)
    for topic, messages in got.items():
        assert [(name, t) for name, t, _ in messages] == [(types[topic], s) for s in stamps], topic
        for _n, t, msg in messages:
            head = msg.transforms[0].header if topic == TF_TOPIC else msg.header
            assert head.stamp.sec * 10**9 + head.stamp.nanosec == t
            assert head.frame_id == ("odom" if topic in (TF_TOPIC, ODOM_TOPIC, PATH_TOPIC) else "cam_left")
    for i, ((_, _, odom), (_, _, tf), (_, _, path_msg)) in enumerate(zip(got[ODOM_TOPIC], got[TF_TOPIC],
                                                                         got[PATH_TOPIC])):
        assert odom.child_frame_id == tf.transforms[0].child_frame_id == "cam_left"
        np.testing.assert_allclose(_matrix(odom.pose.pose), _pose(i), atol=1e-12)
        t = tf.transforms[0].transform
        assert (t.translation.x, t.translation.y, t.translation.z) == tuple(_pose(i)[:3, 3])
        assert [p.header.stamp.sec * 10**9 + p.header.stamp.nanosec for p in path_msg.poses] == stamps[: i + 1]
        for j, p in enumerate(path_msg.poses):
            np.testing.assert_allclose(_matrix(p.pose), _pose(j), atol=1e-12)
    for i, ((_, _, image), (_, _, info), (_, _, cloud)) in enumerate(zip(got[DEPTH_TOPIC], got[CAMERA_INFO_TOPIC],
                                                                         got[POINTS_TOPIC])):
        assert image.encoding == "32FC1" and (image.width, image.height) == (32, 16)
        assert bytes(image.data) == _depth(i).depth_m.astype("<f4").tobytes()
        assert list(info.k) == [200.0, 0.0, 127.0, 0.0, 198.0, 64.0, 0.0, 0.0, 1.0]
        assert [(f.name, f.offset, f.datatype, f.count) for f in cloud.fields] == [
            ("x", 0, 7, 1), ("y", 4, 7, 1), ("z", 8, 7, 1), ("rgb", 12, 7, 1)]
        assert (cloud.height, cloud.point_step, cloud.is_bigendian) == (1, 16, False)
        points = np.frombuffer(bytes(cloud.data), [("x", "<f4"), ("y", "<f4"), ("z", "<f4"), ("rgb", "<u4")])
        xyz, rgb = depth_to_points(_depth(i).depth_m, CAMERA, _frame(i).image, stride=2)
        assert cloud.width == len(points) == len(xyz) == 16 * 8 - 2  # 2 of the strided pixels have no depth
        np.testing.assert_array_equal(np.stack([points["x"], points["y"], points["z"]], 1), xyz)
        packed = points["rgb"]
        np.testing.assert_array_equal(np.stack([packed >> 16, (packed >> 8) & 255, packed & 255], 1), rgb)


def test_frames_without_stamps_and_without_depth(tmp_path: Path) -> None:
    path = tmp_path / "m.mcap"
    sink = McapMotionSink(path)
    for i in range(3):
        frame = Frame(f"{i:06d}", tmp_path / f"{i:06d}.png", i, None, timestamp=0.25 * i if i else None)
        sink.write(frame, MotionResult(_depth(i), [IndexedPose(i, _pose(i))]))
    sink.end(None)
    sink.close()
    got = read(path)
    assert set(got) == {TF_TOPIC, ODOM_TOPIC, PATH_TOPIC}  # no depth asked for
    assert [t for _, t, _ in got[ODOM_TOPIC]] == [0, 250_000_000, 500_000_000]  # 10 Hz, else the frame's time
    assert {m.child_frame_id for _, _, m in got[ODOM_TOPIC]} == {"camera"}


def test_close_without_end_leaves_nothing(tmp_path: Path) -> None:
    path = tmp_path / "new" / "m.mcap"
    sink = McapMotionSink(path, depth=True)
    sink.write(_frame(0), MotionResult(_depth(0), [IndexedPose(0, _pose(0))]))
    sink.close()
    assert not (tmp_path / "new").exists()


def test_a_long_path_is_thinned_to_the_limit_with_the_newest_pose() -> None:
    assert path_indices(5, 10) == [0, 1, 2, 3, 4]
    for count in (MAX_PATH_POSES, MAX_PATH_POSES + 1, 5 * MAX_PATH_POSES + 7, 100_000):
        kept = path_indices(count)
        assert len(kept) <= MAX_PATH_POSES and kept[0] == 0 and kept[-1] == count - 1
        assert kept == sorted(set(kept))
        steps = np.diff(kept[:-1])
        assert len(set(steps.tolist())) <= 1  # even
