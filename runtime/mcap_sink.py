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

Atomic: the file is built in a temporary folder beside ``path`` and renamed onto it by ``end``
(the run completed); ``close`` without ``end`` (an error, Ctrl-C) removes it, and the folders made
for it, leaving nothing half-written.
"""

from __future__ import annotations

import contextlib
import os
import shutil
from pathlib import Path
from typing import Any

import numpy as np

from undemon.atomic import temp_folder, write_failure
from undemon.camera import Camera
from undemon.errors import OutputError
from undemon.runtime.bag import BagFrame, ros_typestore
from undemon.runtime.depth import DepthResult
from undemon.runtime.sources import Frame

__all__ = ["McapDepthSink", "DEPTH_TOPIC", "CAMERA_INFO_TOPIC", "DEFAULT_FRAME_ID", "FRAME_STEP_NS"]

DEPTH_TOPIC = "/undemon/depth/image"
CAMERA_INFO_TOPIC = "/undemon/depth/camera_info"
#: the frame_id of frames that do not come with one (image files, videos)
DEFAULT_FRAME_ID = "camera"
#: the stamp step of frames without a time of their own: 10 Hz
FRAME_STEP_NS = 100_000_000

_IMAGE = "sensor_msgs/msg/Image"
_CAMERA_INFO = "sensor_msgs/msg/CameraInfo"


def _cannot_write(path: Path, exc: OSError) -> OutputError:
    return write_failure(path, exc) or OutputError(f"{path}: cannot write: {exc.strerror or exc}")


class McapDepthSink:
    """Each frame's depth and camera into the ROS 2 MCAP file ``path`` (renamed into place by ``end``).

    Args:
        path: the ``.mcap`` file to write (replaced when it exists).
        frame_id: the frame_id of frames without their own (not from a bag).
    """

    def __init__(self, path: str | os.PathLike[str], frame_id: str = DEFAULT_FRAME_ID) -> None:
        self.path = Path(path)
        self.frame_id = frame_id
        self.typestore = ros_typestore()  # rosbags missing: the install line now, before the run
        self.frames = 0
        self._folder: Path | None = None
        self._made: list[Path] = []  # the folders made for the file, deepest first
        self._writer: Any = None
        self._connections: tuple[Any, Any] | None = None
        self._finished = False

    def _open(self) -> None:
        from rosbags.rosbag2 import StoragePlugin, Writer

        self._made = [p for p in (self.path.parent, *self.path.parent.parents) if not p.exists()]
        self._folder = temp_folder(self.path)
        try:
            writer = Writer(self._folder / "depth", version=9, storage_plugin=StoragePlugin.MCAP)
            writer.open()
            self._writer = writer
            self._connections = (writer.add_connection(DEPTH_TOPIC, _IMAGE, typestore=self.typestore),
                                 writer.add_connection(CAMERA_INFO_TOPIC, _CAMERA_INFO, typestore=self.typestore))
        except OSError as exc:
            raise _cannot_write(self.path, exc) from None

    def _stamp_ns(self, frame: Frame) -> int:
        """The frame's stamp in nanoseconds."""
        if isinstance(frame, BagFrame):
            return frame.stamp_ns
        if frame.timestamp is not None:
            return round(frame.timestamp * 1e9)
        return self.frames * FRAME_STEP_NS

    def write(self, frame: Frame, result: DepthResult) -> None:
        """The frame's depth image and CameraInfo."""
        if self._finished:
            raise RuntimeError(f"{self.path}: written after the end of the run")
        if self._writer is None:
            self._open()
        types = self.typestore.types
        stamp_ns = self._stamp_ns(frame)
        frame_id = frame.frame_id if isinstance(frame, BagFrame) and frame.frame_id else self.frame_id
        header = types["std_msgs/msg/Header"](
            stamp=types["builtin_interfaces/msg/Time"](sec=stamp_ns // 1_000_000_000, nanosec=stamp_ns % 1_000_000_000),
            frame_id=frame_id)
        depth = np.ascontiguousarray(result.depth_m, dtype="<f4")
        h, w = depth.shape
        image = types[_IMAGE](header=header, height=h, width=w, encoding="32FC1", is_bigendian=0, step=w * 4,
                              data=depth.view(np.uint8).reshape(-1))
        info = self._camera_info(header, result.camera, w, h)
        assert self._connections is not None
        try:
            self._writer.write(self._connections[0], stamp_ns, self.typestore.serialize_cdr(image, _IMAGE))
            self._writer.write(self._connections[1], stamp_ns, self.typestore.serialize_cdr(info, _CAMERA_INFO))
        except OSError as exc:
            raise _cannot_write(self.path, exc) from None
        self.frames += 1

    def _camera_info(self, header: Any, camera: Camera, width: int, height: int) -> Any:
        """The CameraInfo of ``camera`` (pixels at the depth image's ``width`` x ``height``)."""
        types = self.typestore.types
        cam = camera if (camera.width, camera.height) == (width, height) else camera.scaled(width, height)
        k = np.array([cam.fx, 0.0, cam.cx, 0.0, cam.fy, cam.cy, 0.0, 0.0, 1.0])
        p = np.array([cam.fx, 0.0, cam.cx, 0.0, 0.0, cam.fy, cam.cy, 0.0, 0.0, 0.0, 1.0, 0.0])
        roi = types["sensor_msgs/msg/RegionOfInterest"](x_offset=0, y_offset=0, height=0, width=0, do_rectify=False)
        return types[_CAMERA_INFO](header=header, height=height, width=width, distortion_model="plumb_bob",
                                   d=np.zeros(5), k=k, r=np.eye(3).reshape(-1), p=p, binning_x=0, binning_y=0,
                                   roi=roi)

    def end(self, tail: Any = None) -> None:
        """The run completed: finish the file and rename it onto ``path`` (once; ``tail`` unused)."""
        if self._finished:
            return
        if self._writer is None:
            self._open()  # a run without frames: an MCAP without messages
        assert self._folder is not None
        try:
            writer, self._writer = self._writer, None
            writer.close()
            built = self._folder / "depth" / "depth.mcap"
            with open(built, "rb") as handle:
                os.fsync(handle.fileno())
            os.replace(built, self.path)
        except OSError as exc:
            raise _cannot_write(self.path, exc) from None
        finally:
            self._remove()
        self._finished = True

    def close(self) -> None:
        """The run ended: without ``end`` (an error, an interrupt) the unfinished file goes, and the
        folders made for it when they are empty."""
        if self._writer is not None:
            writer, self._writer = self._writer, None
            with contextlib.suppress(Exception):
                writer.abort()
        self._remove()
        if not self._finished:
            for folder in self._made:
                with contextlib.suppress(OSError):
                    folder.rmdir()
        self._finished = True

    def _remove(self) -> None:
        folder, self._folder = self._folder, None
        if folder is not None:
            shutil.rmtree(folder, ignore_errors=True)
