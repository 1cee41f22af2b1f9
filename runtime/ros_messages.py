"""ROS 2 messages of the runtime's results, built with rosbags' message types (the ``ros`` extra).

Stamps are integer nanoseconds; poses camera-to-world [4, 4] float64 in metres, in the camera
convention of the runtime (x right, y down, z forward), the world being the first frame's camera:

* ``header``: ``std_msgs/msg/Header``;
* ``depth_image``: ``sensor_msgs/msg/Image`` 32FC1, metres (float32 little endian), NaN where
  there is no depth; ``camera_info``: its ``sensor_msgs/msg/CameraInfo`` (K, P = [K | 0], R = I,
  plumb_bob with D all zero: the depth is of the image as given);
* ``odometry`` (``nav_msgs/msg/Odometry``), ``transforms`` (``tf2_msgs/msg/TFMessage``) and
  ``path`` (``nav_msgs/msg/Path``): a pose as the child frame in the parent (odom) frame;
  covariances and the twist are zero (not estimated);
* ``point_cloud``: ``sensor_msgs/msg/PointCloud2`` of points [N, 3] float32 with colours [N, 3]
  uint8: fields x, y, z (FLOAT32) and rgb (FLOAT32 holding 0x00RRGGBB, the PCL convention viewers
  read as packed RGB), 16 bytes a point, little endian, one row.

``frame_stamp_ns`` and ``frame_id_of`` give a frame's stamp and frame_id as every MCAP of the
runtime writes them.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from undemon.camera import Camera
from undemon.formats.poses import rotation_to_quaternion
from undemon.runtime.bag import BagFrame
from undemon.runtime.sources import Frame

__all__ = ["IMAGE", "CAMERA_INFO", "ODOMETRY", "TF_MESSAGE", "PATH", "POINT_CLOUD2", "DEFAULT_FRAME_ID",
           "FRAME_STEP_NS", "frame_stamp_ns", "frame_id_of", "header", "depth_image", "camera_info", "odometry",
           "transforms", "pose_stamped", "path", "point_cloud"]

IMAGE = "sensor_msgs/msg/Image"
CAMERA_INFO = "sensor_msgs/msg/CameraInfo"
ODOMETRY = "nav_msgs/msg/Odometry"
TF_MESSAGE = "tf2_msgs/msg/TFMessage"
PATH = "nav_msgs/msg/Path"
POINT_CLOUD2 = "sensor_msgs/msg/PointCloud2"
#: the frame_id of frames that do not come with one (image files, videos)
DEFAULT_FRAME_ID = "camera"
#: the stamp step of frames without a time of their own: 10 Hz
FRAME_STEP_NS = 100_000_000


def frame_stamp_ns(frame: Frame, position: int) -> int:
    """A frame's stamp (ns): a bag's header stamp, else its time (a video's, ``times.txt``), else
    ``position`` (its place in the run) at 10 Hz."""
    if isinstance(frame, BagFrame):
        return frame.stamp_ns
    if frame.timestamp is not None:
        return round(frame.timestamp * 1e9)
    return position * FRAME_STEP_NS


def frame_id_of(frame: Frame, default: str = DEFAULT_FRAME_ID) -> str:
    """A bag frame's header frame_id, else ``default``."""
    return frame.frame_id if isinstance(frame, BagFrame) and frame.frame_id else default


def header(typestore: Any, stamp_ns: int, frame_id: str) -> Any:
    """A ``std_msgs/msg/Header``."""
    types = typestore.types
    sec, nanosec = divmod(int(stamp_ns), 1_000_000_000)
    return types["std_msgs/msg/Header"](stamp=types["builtin_interfaces/msg/Time"](sec=sec, nanosec=nanosec),
                                        frame_id=frame_id)


def depth_image(typestore: Any, head: Any, depth_m: np.ndarray) -> Any:
    """A 32FC1 ``sensor_msgs/msg/Image`` of depth (H, W) in metres."""
    depth = np.ascontiguousarray(depth_m, dtype="<f4")
    h, w = depth.shape
    return typestore.types[IMAGE](header=head, height=h, width=w, encoding="32FC1", is_bigendian=0, step=w * 4,
                                  data=depth.view(np.uint8).reshape(-1))


def camera_info(typestore: Any, head: Any, camera: Camera, width: int, height: int) -> Any:
    """The ``sensor_msgs/msg/CameraInfo`` of ``camera`` at ``width`` x ``height`` pixels (scaled to it)."""
    types = typestore.types
    cam = camera if (camera.width, camera.height) == (width, height) else camera.scaled(width, height)
    k = np.array([cam.fx, 0.0, cam.cx, 0.0, cam.fy, cam.cy, 0.0, 0.0, 1.0])
    p = np.array([cam.fx, 0.0, cam.cx, 0.0, 0.0, cam.fy, cam.cy, 0.0, 0.0, 0.0, 1.0, 0.0])
    roi = types["sensor_msgs/msg/RegionOfInterest"](x_offset=0, y_offset=0, height=0, width=0, do_rectify=False)
    return types[CAMERA_INFO](header=head, height=height, width=width, distortion_model="plumb_bob", d=np.zeros(5),
                              k=k, r=np.eye(3).reshape(-1), p=p, binning_x=0, binning_y=0, roi=roi)


def _pose(typestore: Any, pose: np.ndarray) -> Any:
    """A ``geometry_msgs/msg/Pose`` of a [4, 4] pose."""
    types = typestore.types
    t = np.asarray(pose, np.float64)[:3, 3]
    qx, qy, qz, qw = (float(v) for v in rotation_to_quaternion(np.asarray(pose, np.float64)[:3, :3]))
    return types["geometry_msgs/msg/Pose"](position=types["geometry_msgs/msg/Point"](x=t[0], y=t[1], z=t[2]),
                                           orientation=types["geometry_msgs/msg/Quaternion"](x=qx, y=qy, z=qz, w=qw))


def odometry(typestore: Any, head: Any, child_frame_id: str, pose: np.ndarray) -> Any:
    """A ``nav_msgs/msg/Odometry``: ``pose`` of ``child_frame_id`` in ``head.frame_id``; no twist."""
    types = typestore.types
    vector = types["geometry_msgs/msg/Vector3"]
    twist = types["geometry_msgs/msg/Twist"](linear=vector(x=0.0, y=0.0, z=0.0), angular=vector(x=0.0, y=0.0, z=0.0))
    return types[ODOMETRY](
        header=head, child_frame_id=child_frame_id,
        pose=types["geometry_msgs/msg/PoseWithCovariance"](pose=_pose(typestore, pose), covariance=np.zeros(36)),
        twist=types["geometry_msgs/msg/TwistWithCovariance"](twist=twist, covariance=np.zeros(36)))


def transforms(typestore: Any, head: Any, child_frame_id: str, pose: np.ndarray) -> Any:
    """A ``tf2_msgs/msg/TFMessage`` of one transform: ``head.frame_id`` -> ``child_frame_id``."""
    types = typestore.types
    p = _pose(typestore, pose)
    translation = types["geometry_msgs/msg/Vector3"](x=p.position.x, y=p.position.y, z=p.position.z)
    transform = types["geometry_msgs/msg/Transform"](translation=translation, rotation=p.orientation)
    stamped = types["geometry_msgs/msg/TransformStamped"](header=head, child_frame_id=child_frame_id,
                                                          transform=transform)
    return types[TF_MESSAGE](transforms=[stamped])


def pose_stamped(typestore: Any, stamp_ns: int, frame_id: str, pose: np.ndarray) -> Any:
    """A ``geometry_msgs/msg/PoseStamped`` of a [4, 4] pose in ``frame_id``."""
    return typestore.types["geometry_msgs/msg/PoseStamped"](header=header(typestore, stamp_ns, frame_id),
                                                            pose=_pose(typestore, pose))


def path(typestore: Any, head: Any, poses: Sequence[Any]) -> Any:
    """A ``nav_msgs/msg/Path`` of ``poses`` (``pose_stamped`` messages in ``head.frame_id``)."""
    return typestore.types[PATH](header=head, poses=list(poses))


def point_cloud(typestore: Any, head: Any, xyz: np.ndarray, rgb: np.ndarray) -> Any:
    """A ``sensor_msgs/msg/PointCloud2`` of points [N, 3] (metres) and colours [N, 3] uint8."""
    types = typestore.types
    field = types["sensor_msgs/msg/PointField"]
    points = np.empty(len(xyz), dtype=[("x", "<f4"), ("y", "<f4"), ("z", "<f4"), ("rgb", "<u4")])
    points["x"], points["y"], points["z"] = xyz[:, 0], xyz[:, 1], xyz[:, 2]
    colour = np.asarray(rgb, np.uint32)
    points["rgb"] = (colour[:, 0] << 16) | (colour[:, 1] << 8) | colour[:, 2]
    fields = [field(name=n, offset=4 * i, datatype=field.FLOAT32, count=1)
              for i, n in enumerate(("x", "y", "z", "rgb"))]
    return types[POINT_CLOUD2](header=head, height=1, width=len(points), fields=fields, is_bigendian=False,
                               point_step=16, row_step=16 * len(points), data=points.view(np.uint8).reshape(-1),
                               is_dense=True)
