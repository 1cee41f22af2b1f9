"""A live view of a sequence's motion over Foxglove's WebSocket protocol (``--foxglove HOST:PORT``).

``LiveView`` is a sink of ``MotionResult``s (``undemon.runtime.estimators``) that serves, with the
official SDK of the protocol (``foxglove-sdk``, the ``live`` extra), as the frames are computed:

* ``IMAGE_TOPIC``: the frame (``foxglove.RawImage``, rgb8 or mono8);
* ``DEPTH_TOPIC``: its depth (``foxglove.RawImage`` 32FC1, metres, NaN where there is none: the
  Image panel's colour map shows it) and ``CAMERA_TOPIC`` (``foxglove.CameraCalibration``);
* with ``points_stride``: ``POINTS_TOPIC`` (``foxglove.PointCloud``: x, y, z float32 in the camera
  frame and red, green, blue, alpha uint8, every ``points_stride``-th pixel);
* when its pose comes (frames later): ``TF_TOPIC`` (``foxglove.FrameTransforms``, ``odom`` -> the
  camera frame), ``POSE_TOPIC`` (``foxglove.PoseInFrame``) and ``PATH_TOPIC``
  (``foxglove.PosesInFrame``: the trajectory so far, thinned as the MCAP's path, so that a viewer
  who connects late still sees the whole drive).

Stamps and frame ids are those of the MCAP files (``undemon.runtime.ros_messages``); ``odom`` is the
first frame's camera frame. The server listens on loopback unless told otherwise: the protocol has
no authentication (``listen_address``). A slow viewer loses the oldest queued messages, never
slows the run; ``wait_for_viewer`` holds the run until a viewer subscribes.
"""

from __future__ import annotations

import ipaddress
import threading
from typing import Any

import numpy as np

from undemon.errors import BadInputError, OutputError, first_line
from undemon.formats.poses import rotation_to_quaternion
from undemon.runtime import ros_messages as ros
from undemon.runtime.estimators import IndexedPose, MotionResult
from undemon.runtime.image import to_rgb8
from undemon.runtime.mcap_motion_sink import ODOM_FRAME_ID, path_indices
from undemon.runtime.pointcloud import depth_to_points
from undemon.runtime.sources import Frame
from undemon.wording import install_hint

__all__ = ["LiveView", "listen_address", "require_sdk", "DEFAULT_PORT", "IMAGE_TOPIC", "DEPTH_TOPIC", "CAMERA_TOPIC",
           "POINTS_TOPIC", "TF_TOPIC", "POSE_TOPIC", "PATH_TOPIC"]

#: Foxglove's default WebSocket port
DEFAULT_PORT = 8765
IMAGE_TOPIC = "/undemon/image"
DEPTH_TOPIC = "/undemon/depth/image"
CAMERA_TOPIC = "/undemon/depth/camera_info"
POINTS_TOPIC = "/undemon/points"
TF_TOPIC = "/tf"
POSE_TOPIC = "/undemon/pose"
PATH_TOPIC = "/undemon/path"


def listen_address(text: str, public: bool = False) -> tuple[str, int]:
    """(host, port) of ``HOST:PORT``, ``[IPv6]:PORT`` or ``PORT`` (host 127.0.0.1); BadInputError for a
    malformed one, and for a host that is not loopback unless ``public``."""
    value = text.strip()
    host, sep, port_text = value.rpartition(":")
    if not sep:
        host, port_text = "127.0.0.1", value
    host = host[1:-1] if host.startswith("[") and host.endswith("]") else host
    if not host or not port_text.isdigit() or not 0 <= int(port_text) <= 65535:
        raise BadInputError(f"--foxglove {text}: expected HOST:PORT (e.g. 127.0.0.1:{DEFAULT_PORT}) or a port")
    if not public and not _loopback(host):
        raise BadInputError(f"--foxglove {text}: {host} is not a loopback address; the live view has no "
                            "authentication (whoever reaches the port sees the stream): add --foxglove-public "
                            "to listen there")
    return host, int(port_text)


def _loopback(host: str) -> bool:
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False


def require_sdk() -> Any:
    """The foxglove package (BadInputError with the install line when it is missing)."""
    try:
        import foxglove
        import foxglove.channels
        import foxglove.messages
        import foxglove.websocket
    except ImportError:
        raise BadInputError(f"the live view needs the foxglove-sdk package: {install_hint('live')}") from None
    return foxglove


def _listener(fg: Any) -> Any:
    """A server listener whose ``subscribed`` event is set when a viewer subscribes to a channel."""

    class Listener(fg.websocket.ServerListener):
        def __init__(self) -> None:
            self.subscribed = threading.Event()

        def on_subscribe(self, client: Any, channel: Any) -> None:
            self.subscribed.set()

    return Listener()


class LiveView:
    """Serves each frame's image, depth, pose and the path so far on ``host``:``port`` (0: a free port).

    Args:
        points_stride: also the frame's depth as a point cloud of every ``points_stride``-th pixel (0: none).
        frame_id: the camera frame of frames without their own (not from a bag).
    """

    needs_depth = True

    def __init__(self, host: str = "127.0.0.1", port: int = DEFAULT_PORT, *, points_stride: int = 0,
                 frame_id: str = ros.DEFAULT_FRAME_ID) -> None:
        fg = require_sdk()
        self.fg, self.messages, self.points_stride, self.frame_id = fg, fg.messages, int(points_stride), frame_id
        self.context = fg.Context()
        self.listener = _listener(fg)
        try:
            self.server = fg.start_server(name="undemon", host=host, port=int(port), context=self.context,
                                          server_listener=self.listener)
        except Exception as exc:  # noqa: BLE001 - the SDK's bind errors (RuntimeError, FoxgloveError): one line
            raise OutputError(f"{host}:{port}: cannot listen there ({first_line(exc)})") from None
        self.host, self.port = host, int(self.server.port)
        ch = fg.channels
        self.channels = {IMAGE_TOPIC: ch.RawImageChannel(IMAGE_TOPIC, context=self.context),
                         DEPTH_TOPIC: ch.RawImageChannel(DEPTH_TOPIC, context=self.context),
                         CAMERA_TOPIC: ch.CameraCalibrationChannel(CAMERA_TOPIC, context=self.context),
                         TF_TOPIC: ch.FrameTransformsChannel(TF_TOPIC, context=self.context),
                         POSE_TOPIC: ch.PoseInFrameChannel(POSE_TOPIC, context=self.context),
                         PATH_TOPIC: ch.PosesInFrameChannel(PATH_TOPIC, context=self.context)}
        if self.points_stride:
            self.channels[POINTS_TOPIC] = ch.PointCloudChannel(POINTS_TOPIC, context=self.context)
        self._waiting: dict[int, tuple[int, str]] = {}  # frame -> (stamp, frame_id) until its pose comes
        self._path: list[Any] = []
        self._closed = False

    @property
    def url(self) -> str:
        """The address a viewer connects to."""
        host = f"[{self.host}]" if ":" in self.host else self.host
        return f"ws://{host}:{self.port}"

    def wait_for_viewer(self, seconds: float) -> bool:
        """Wait up to ``seconds`` for a viewer to subscribe to a channel; whether one did."""
        return self.listener.subscribed.wait(max(0.0, float(seconds)))

    def write(self, frame: Frame, result: MotionResult) -> None:
        """The frame's image, depth, camera and points now; the poses that came."""
        stamp_ns = ros.frame_stamp_ns(frame, frame.index)
        frame_id = ros.frame_id_of(frame, self.frame_id)
        self._waiting[frame.index] = (stamp_ns, frame_id)
        stamp = self._time(stamp_ns)
        if frame.image is not None:
            self.channels[IMAGE_TOPIC].log(self._image(frame.image, stamp, frame_id))
        if result.depth is not None:
            self._depth(frame, result, stamp, frame_id)
        self._poses(result.poses)

    def end(self, tail: MotionResult | None = None) -> None:
        """The last poses."""
        self._poses([] if tail is None else tail.poses)

    def close(self) -> None:
        """Stop the server (once)."""
        if not self._closed:
            self._closed = True
            self.server.stop()

    def _time(self, stamp_ns: int) -> Any:
        sec, nsec = divmod(int(stamp_ns), 1_000_000_000)
        return self.messages.Timestamp(sec=sec, nsec=nsec)

    def _image(self, image: np.ndarray, stamp: Any, frame_id: str) -> Any:
        pixels = np.ascontiguousarray(image if image.ndim == 2 else to_rgb8(image))
        h, w = pixels.shape[:2]
        channels = 1 if pixels.ndim == 2 else 3
        return self.messages.RawImage(timestamp=stamp, frame_id=frame_id, width=w, height=h,
                                      encoding="mono8" if channels == 1 else "rgb8", step=w * channels,
                                      data=pixels.tobytes())

    def _depth(self, frame: Frame, result: MotionResult, stamp: Any, frame_id: str) -> None:
        m, depth = self.messages, result.depth
        assert depth is not None
        d = np.ascontiguousarray(depth.depth_m, dtype="<f4")
        h, w = d.shape
        self.channels[DEPTH_TOPIC].log(m.RawImage(timestamp=stamp, frame_id=frame_id, width=w, height=h,
                                                  encoding="32FC1", step=w * 4, data=d.tobytes()))
        cam = depth.camera if (depth.camera.width, depth.camera.height) == (w, h) else depth.camera.scaled(w, h)
        self.channels[CAMERA_TOPIC].log(m.CameraCalibration(
            timestamp=stamp, frame_id=frame_id, width=w, height=h, distortion_model="plumb_bob", D=[0.0] * 5,
            K=[cam.fx, 0.0, cam.cx, 0.0, cam.fy, cam.cy, 0.0, 0.0, 1.0], R=[1.0, 0, 0, 0, 1.0, 0, 0, 0, 1.0],
            P=[cam.fx, 0.0, cam.cx, 0.0, 0.0, cam.fy, cam.cy, 0.0, 0.0, 0.0, 1.0, 0.0]))
        if self.points_stride:
            rgb = to_rgb8(frame.image) if frame.image is not None else None
            xyz, colours = depth_to_points(depth.depth_m, depth.camera, rgb, stride=self.points_stride)
            self.channels[POINTS_TOPIC].log(self._cloud(xyz, colours, stamp, frame_id))

    def _cloud(self, xyz: np.ndarray, rgb: np.ndarray, stamp: Any, frame_id: str) -> Any:
        m = self.messages
        points = np.empty(len(xyz), dtype=[("x", "<f4"), ("y", "<f4"), ("z", "<f4"), ("red", "u1"), ("green", "u1"),
                                           ("blue", "u1"), ("alpha", "u1")])
        points["x"], points["y"], points["z"] = xyz[:, 0], xyz[:, 1], xyz[:, 2]
        points["red"], points["green"], points["blue"], points["alpha"] = rgb[:, 0], rgb[:, 1], rgb[:, 2], 255
        kinds = m.PackedElementFieldNumericType
        fields = [m.PackedElementField(name=n, offset=4 * i, type=kinds.Float32) for i, n in enumerate("xyz")]
        fields += [m.PackedElementField(name=n, offset=12 + i, type=kinds.Uint8)
                   for i, n in enumerate(("red", "green", "blue", "alpha"))]
        return m.PointCloud(timestamp=stamp, frame_id=frame_id, pose=self._pose(np.eye(4)), point_stride=16,
                            fields=fields, data=points.tobytes())

    def _parts(self, pose: np.ndarray) -> tuple[Any, Any]:
        """(translation ``Vector3``, rotation ``Quaternion``) of a [4, 4] pose."""
        m = self.messages
        qx, qy, qz, qw = (float(v) for v in rotation_to_quaternion(pose[:3, :3]))
        return (m.Vector3(x=float(pose[0, 3]), y=float(pose[1, 3]), z=float(pose[2, 3])),
                m.Quaternion(x=qx, y=qy, z=qz, w=qw))

    def _pose(self, pose: np.ndarray) -> Any:
        position, orientation = self._parts(pose)
        return self.messages.Pose(position=position, orientation=orientation)

    def _poses(self, poses: list[IndexedPose]) -> None:
        m = self.messages
        for p in poses:
            stamp_ns, frame_id = self._waiting.pop(p.index)
            stamp, pose = self._time(stamp_ns), self._pose(p.pose)
            self._path.append(pose)
            translation, rotation = self._parts(p.pose)
            self.channels[TF_TOPIC].log(m.FrameTransforms(transforms=[m.FrameTransform(
                timestamp=stamp, parent_frame_id=ODOM_FRAME_ID, child_frame_id=frame_id, translation=translation,
                rotation=rotation)]))
            self.channels[POSE_TOPIC].log(m.PoseInFrame(timestamp=stamp, frame_id=ODOM_FRAME_ID, pose=pose))
            kept = [self._path[i] for i in path_indices(len(self._path))]
            self.channels[PATH_TOPIC].log(m.PosesInFrame(timestamp=stamp, frame_id=ODOM_FRAME_ID, poses=kept))
