"""A sequence's motion as one ROS 2 MCAP file (``undemon-infer odometry --mcap PATH``).

``McapMotionSink`` takes ``MotionResult``s (``undemon.runtime.estimators``) and writes, per frame,
with the frame's stamp and frame_id (``undemon.runtime.ros_messages.frame_stamp_ns`` /
``frame_id_of``: a bag's header stamp and frame_id; else the frame's time, or its place at 10 Hz,
and ``camera``), all at that stamp and in frame order:

* ``/tf`` (``tf2_msgs/msg/TFMessage``): ``odom`` -> the camera frame, the frame's pose;
* ``ODOM_TOPIC`` (``nav_msgs/msg/Odometry``): the same pose (no twist, zero covariances);
* ``PATH_TOPIC`` (``nav_msgs/msg/Path``): the trajectory so far, at most ``MAX_PATH_POSES`` poses
  (a longer one evenly thinned, the newest pose always in it). A viewer shows the latest message
  of a topic at the playhead, so a path written once at the end would appear only there; one per
  frame grows with the playback and, when seeking, shows the drive up to that moment;
* with ``depth``: ``DEPTH_TOPIC`` (32FC1 metres, NaN where there is no depth) and its CameraInfo on
  ``CAMERA_INFO_TOPIC``, as ``undemon-infer depth --mcap`` writes them;
* with ``points_stride``: ``POINTS_TOPIC`` (``sensor_msgs/msg/PointCloud2``): the frame's depth as
  points in the camera frame, every ``points_stride``-th row and column, coloured by the image.

``odom`` is the first frame's camera frame (x right, y down, z forward, metres), the poses
camera-to-world. A frame's pose comes frames after it (``IndexedPose.index``): its messages are
kept until then, so that the file is in stamp order. Atomic (``undemon.runtime.mcap_file``): the
file appears at ``end``; ``close`` without ``end`` leaves nothing.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from undemon.runtime import ros_messages as ros
from undemon.runtime.estimators import IndexedPose, MotionResult
from undemon.runtime.image import to_rgb8
from undemon.runtime.mcap_file import McapFile
from undemon.runtime.mcap_sink import CAMERA_INFO_TOPIC, DEPTH_TOPIC
from undemon.runtime.pointcloud import depth_to_points
from undemon.runtime.sources import Frame

__all__ = ["McapMotionSink", "ODOM_TOPIC", "TF_TOPIC", "PATH_TOPIC", "POINTS_TOPIC", "ODOM_FRAME_ID",
           "MAX_PATH_POSES", "path_indices"]

ODOM_TOPIC = "/undemon/odom"
TF_TOPIC = "/tf"
PATH_TOPIC = "/undemon/path"
POINTS_TOPIC = "/undemon/points"
ODOM_FRAME_ID = "odom"
#: the most poses in one Path message (a longer trajectory is thinned evenly)
MAX_PATH_POSES = 1000


def path_indices(count: int, limit: int = MAX_PATH_POSES) -> list[int]:
    """The poses of a path of ``count`` poses that a message of at most ``limit`` carries: all, or
    every k-th (k = ceil(count / (limit - 1))) and the newest."""
    if count <= limit:
        return list(range(count))
    step = -(-count // (limit - 1))
    kept = list(range(0, count, step))
    return kept if kept[-1] == count - 1 else [*kept, count - 1]


@dataclass
class _Waiting:
    """A frame's stamp, frame_id and messages (topic, message) until its pose comes."""

    stamp_ns: int
    frame_id: str
    messages: list[tuple[str, Any]] = field(default_factory=list)


class McapMotionSink:
    """Each frame's pose, the path so far and (optionally) its depth and points into ``path``.

    Args:
        path: the ``.mcap`` file (replaced when it exists).
        depth: also the depth image and its CameraInfo per frame.
        points_stride: also a PointCloud2 of every ``points_stride``-th pixel (0: none).
        frame_id: the camera frame of frames without their own (not from a bag).
    """

    def __init__(self, path: str | os.PathLike[str], *, depth: bool = False, points_stride: int = 0,
                 frame_id: str = ros.DEFAULT_FRAME_ID) -> None:
        self.path, self.depth, self.points_stride, self.frame_id = Path(path), depth, int(points_stride), frame_id
        topics = {TF_TOPIC: ros.TF_MESSAGE, ODOM_TOPIC: ros.ODOMETRY, PATH_TOPIC: ros.PATH}
        if depth:
            topics |= {DEPTH_TOPIC: ros.IMAGE, CAMERA_INFO_TOPIC: ros.CAMERA_INFO}
        if self.points_stride:
            topics[POINTS_TOPIC] = ros.POINT_CLOUD2
        self.file = McapFile(self.path, topics)
        self.typestore = self.file.typestore
        self._waiting: dict[int, _Waiting] = {}
        self._path: list[Any] = []  # PoseStamped of every frame written

    @property
    def needs_depth(self) -> bool:
        """Whether the frames' depth is needed (the depth image or the points)."""
        return self.depth or self.points_stride > 0

    @property
    def frames(self) -> int:
        """The frames whose pose was written."""
        return len(self._path)

    def write(self, frame: Frame, result: MotionResult) -> None:
        """Keep the frame's stamp, frame_id and depth messages; write the frames whose pose came."""
        stamp_ns = ros.frame_stamp_ns(frame, frame.index)
        waiting = _Waiting(stamp_ns, ros.frame_id_of(frame, self.frame_id))
        if result.depth is not None and self.needs_depth:
            head = ros.header(self.typestore, stamp_ns, waiting.frame_id)
            if self.depth:
                image = ros.depth_image(self.typestore, head, result.depth.depth_m)
                waiting.messages += [(DEPTH_TOPIC, image), (CAMERA_INFO_TOPIC, ros.camera_info(
                    self.typestore, head, result.depth.camera, image.width, image.height))]
            if self.points_stride:
                rgb = to_rgb8(frame.image) if frame.image is not None else None
                xyz, colours = depth_to_points(result.depth.depth_m, result.depth.camera, rgb,
                                               stride=self.points_stride)
                waiting.messages.append((POINTS_TOPIC, ros.point_cloud(self.typestore, head, xyz, colours)))
        self._waiting[frame.index] = waiting
        self._write_poses(result.poses)

    def end(self, tail: MotionResult | None = None) -> None:
        """The last poses; the file takes its name."""
        self._write_poses([] if tail is None else tail.poses)
        self.file.finish()

    def close(self) -> None:
        """Without ``end``: the unfinished file goes."""
        self.file.abort()

    def _write_poses(self, poses: list[IndexedPose]) -> None:
        ts = self.typestore
        for p in poses:
            waiting = self._waiting.pop(p.index)
            stamp, frame_id = waiting.stamp_ns, waiting.frame_id
            head = ros.header(ts, stamp, ODOM_FRAME_ID)
            self._path.append(ros.pose_stamped(ts, stamp, ODOM_FRAME_ID, p.pose))
            self.file.write(TF_TOPIC, stamp, ros.transforms(ts, head, frame_id, p.pose))
            self.file.write(ODOM_TOPIC, stamp, ros.odometry(ts, head, frame_id, p.pose))
            kept = [self._path[i] for i in path_indices(len(self._path))]
            self.file.write(PATH_TOPIC, stamp, ros.path(ts, head, kept))
            for topic, message in waiting.messages:
                self.file.write(topic, stamp, message)
