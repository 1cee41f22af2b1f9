"""Depth as one ROS 2 MCAP file for a whole run (``undemon-infer depth --mcap PATH``).

``McapDepthSink`` writes, per frame and in order, on the topics ``DEPTH_TOPIC`` and
``CAMERA_INFO_TOPIC`` (the CameraInfo beside the image, where viewers look for it):

* ``sensor_msgs/msg/Image``: encoding 32FC1, the depth in metres (float32, little endian), NaN
  where the frame has no depth (``undemon.runtime.depth.DepthResult``), at the input image's size;
* ``sensor_msgs/msg/CameraInfo``: that size, the camera the depth was computed with as K and
  P = [K | 0], R = I, plumb_bob with D all zero (the depth is of the image as given).

Both carry the frame's stamp (a bag's header stamp; a video's frame time; else the frame's
position in the run at 10 Hz, as odometry's TUM poses) and frame_id (a bag's image header's; else
``DEFAULT_FRAME_ID``), and the MCAP's log time is that stamp. The file is a rosbag2 MCAP
(profile ros2, CDR messages, ros2msg schemas) written with rosbags (the ``ros`` extra), the
layout that ``ros2 bag`` records and Foxglove reads.

Atomic (``undemon.runtime.mcap_file.McapFile``): the file is built in a temporary folder beside
``path`` and renamed onto it by ``end`` (the run completed); ``close`` without ``end`` (an error,
Ctrl-C) removes it, and the folders made for it, leaving nothing half-written. The messages are
built by ``undemon.runtime.ros_messages``.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

from undemon.runtime.depth import DepthResult
from undemon.runtime.mcap_file import McapFile
from undemon.runtime.ros_messages import (
    CAMERA_INFO,
    DEFAULT_FRAME_ID,
    FRAME_STEP_NS,
    IMAGE,
    camera_info,
    depth_image,
    frame_id_of,
    frame_stamp_ns,
    header,
)
from undemon.runtime.sources import Frame

__all__ = ["McapDepthSink", "DEPTH_TOPIC", "CAMERA_INFO_TOPIC", "DEFAULT_FRAME_ID", "FRAME_STEP_NS"]

DEPTH_TOPIC = "/undemon/depth/image"
CAMERA_INFO_TOPIC = "/undemon/depth/camera_info"


class McapDepthSink:
    """Each frame's depth and camera into the ROS 2 MCAP file ``path`` (renamed into place by ``end``).

    Args:
        path: the ``.mcap`` file to write (replaced when it exists).
        frame_id: the frame_id of frames without their own (not from a bag).
    """

    def __init__(self, path: str | os.PathLike[str], frame_id: str = DEFAULT_FRAME_ID) -> None:
        self.path = Path(path)
        self.frame_id = frame_id
        self.file = McapFile(self.path, {DEPTH_TOPIC: IMAGE, CAMERA_INFO_TOPIC: CAMERA_INFO})
        self.typestore = self.file.typestore  # rosbags missing: the install line now, before the run
        self.frames = 0

    def write(self, frame: Frame, result: DepthResult) -> None:
        """The frame's depth image and CameraInfo."""
        stamp_ns = frame_stamp_ns(frame, self.frames)
        head = header(self.typestore, stamp_ns, frame_id_of(frame, self.frame_id))
        image = depth_image(self.typestore, head, result.depth_m)
        self.file.write(DEPTH_TOPIC, stamp_ns, image)
        self.file.write(CAMERA_INFO_TOPIC, stamp_ns, camera_info(self.typestore, head, result.camera, image.width,
                                                                 image.height))
        self.frames += 1

    def end(self, tail: Any = None) -> None:
        """The run completed: finish the file and rename it onto ``path`` (once; ``tail`` unused)."""
        self.file.finish()

    def close(self) -> None:
        """The run ended: without ``end`` (an error, an interrupt) the unfinished file goes, and the
        folders made for it when they are empty."""
        self.file.abort()
