"""ROS 2 bags for the tests, written with rosbags from a few small frames of the sample sequence
(tests/conftest.py puts this folder on sys.path).

``sample_frames(n)``: RGB uint8 frames 128x256 (``samples/sequence/image_2``, resized).
``write_bag(path, frames, encoding, storage)``: a rosbag2 folder with the frames on ``TOPIC`` in
one of ``ENCODINGS`` (Image rgb8, bgr8, mono8, mono16; CompressedImage jpeg, png) and a CameraInfo
on ``INFO_TOPIC``; ``reference_image(frame, encoding)``: the pixels the bag's frame must decode to
(as an image file of those pixels reads). ``read_by_topic`` and ``pose_matrix`` read back the
MCAP files the project writes with mcap + mcap-ros2-support, readers other than the writer;
``write_stereo_bag`` a rectified stereo pair's two image topics with their CameraInfos.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import cv2
import numpy as np

__all__ = ["ROOT", "TOPIC", "INFO_TOPIC", "ENCODINGS", "LOSSLESS", "STORAGES", "CAMERA", "sample_frames", "encoded",
           "reference_image", "reference_file", "write_bag", "mono16_of", "bag_file",
           "read_by_topic", "pose_matrix", "LEFT_TOPIC", "RIGHT_TOPIC", "write_stereo_bag"]

ROOT = Path(__file__).resolve().parents[2]
TOPIC = "/cam/left/image_raw"
INFO_TOPIC = "/cam/left/camera_info"
ENCODINGS = ("rgb8", "bgr8", "mono8", "mono16", "jpeg", "png")
#: encodings whose frames are the exact pixels
LOSSLESS = ("rgb8", "bgr8", "mono8", "mono16", "png")
STORAGES = ("sqlite3", "mcap")
#: the recorded camera (K) at 256x128: fx, fy, cx, cy
CAMERA = (200.0, 198.0, 127.0, 64.0)
#: the first stamp: 2026-01-01 plus a fraction that a float of seconds cannot hold exactly
STAMP0_NS = 1_767_225_600_123_456_789
STEP_NS = 100_000_000


def sample_frames(n: int = 3) -> list[np.ndarray]:
    """The first ``n`` frames of the sample sequence as RGB uint8 (128, 256, 3)."""
    files = sorted((ROOT / "samples" / "sequence" / "image_2").glob("*.png"))[:n]
    return [cv2.resize(cv2.imread(str(f))[:, :, ::-1], (256, 128), interpolation=cv2.INTER_AREA) for f in files]


def mono16_of(rgb: np.ndarray) -> np.ndarray:
    """A 16-bit gray image of ``rgb`` (the gray level in the high byte, a pattern in the low one)."""
    gray = cv2.cvtColor(rgb, cv2.COLOR_RGB2GRAY).astype(np.uint16)
    low = (np.arange(gray.size, dtype=np.uint16).reshape(gray.shape) * 37) % 256
    return gray * 256 + low


def encoded(rgb: np.ndarray, encoding: str) -> bytes | np.ndarray:
    """The frame as a message carries it: raw pixels (Image) or the file's bytes (CompressedImage)."""
    if encoding == "rgb8":
        return rgb
    if encoding == "bgr8":
        return np.ascontiguousarray(rgb[:, :, ::-1])
    if encoding == "mono8":
        return cv2.cvtColor(rgb, cv2.COLOR_RGB2GRAY)
    if encoding == "mono16":
        return mono16_of(rgb)
    ok, buf = cv2.imencode(".jpg" if encoding == "jpeg" else ".png", rgb[:, :, ::-1], [cv2.IMWRITE_JPEG_QUALITY, 90])
    assert ok
    return buf.tobytes()


def reference_image(rgb: np.ndarray, encoding: str) -> np.ndarray:
    """What the bag's frame decodes to: RGB (H, W, 3) or gray (H, W) uint8."""
    if encoding in ("rgb8", "bgr8", "png"):
        return rgb
    if encoding == "mono8":
        return cv2.cvtColor(rgb, cv2.COLOR_RGB2GRAY)
    if encoding == "mono16":  # the full 16-bit range to 8 bits, as the runtime maps 16-bit images
        return np.clip(np.rint(mono16_of(rgb).astype(np.float32) * np.float32(1 / 65535) * 255), 0, 255).astype(
            np.uint8)
    data = encoded(rgb, "jpeg")
    return cv2.imdecode(np.frombuffer(data, np.uint8), cv2.IMREAD_COLOR)[:, :, ::-1]


def reference_file(folder: Path, index: int, rgb: np.ndarray, encoding: str) -> Path:
    """An image file of the frame's pixels (the JPEG's own bytes for jpeg), named ``f_INDEX``."""
    folder.mkdir(parents=True, exist_ok=True)
    if encoding == "jpeg":
        path = folder / f"f_{index:06d}.jpg"
        path.write_bytes(encoded(rgb, "jpeg"))
        return path
    path = folder / f"f_{index:06d}.png"
    image = reference_image(rgb, encoding)
    assert cv2.imwrite(str(path), image if image.ndim == 2 else image[:, :, ::-1])
    return path


def _typestore():
    from rosbags.typesys import Stores, get_typestore

    return get_typestore(Stores.ROS2_HUMBLE)


def _header(ts, stamp_ns: int, frame_id: str):
    t = ts.types
    return t["std_msgs/msg/Header"](stamp=t["builtin_interfaces/msg/Time"](sec=stamp_ns // 10**9,
                                                                            nanosec=stamp_ns % 10**9),
                                    frame_id=frame_id)


def image_message(ts, rgb: np.ndarray, encoding: str, stamp_ns: int, frame_id: str = "cam_left",
                  raw_encoding: str | None = None, pad: int = 0):
    """The ``sensor_msgs`` message of one frame (``raw_encoding``: another name in the message;
    ``pad``: bytes of padding at the end of each row)."""
    t = ts.types
    header = _header(ts, stamp_ns, frame_id)
    data = encoded(rgb, encoding)
    if isinstance(data, bytes):
        return t["sensor_msgs/msg/CompressedImage"](header=header, format=encoding,
                                                    data=np.frombuffer(data, np.uint8).copy())
    h, w = data.shape[:2]
    rows = data.astype("<u2").view(np.uint8).reshape(h, -1) if data.dtype == np.uint16 else data.reshape(h, -1)
    if pad:
        rows = np.hstack([rows, np.full((h, pad), 7, np.uint8)])
    return t["sensor_msgs/msg/Image"](header=header, height=h, width=w, encoding=raw_encoding or encoding,
                                      is_bigendian=0, step=rows.shape[1], data=np.ascontiguousarray(rows).reshape(-1))


def camera_info(ts, stamp_ns: int, width: int = 256, height: int = 128, camera: Sequence[float] = CAMERA):
    """A CameraInfo of ``camera`` (fx, fy, cx, cy) at ``width`` x ``height`` (K; P with other numbers)."""
    t = ts.types
    fx, fy, cx, cy = camera
    k = np.array([fx, 0, cx, 0, fy, cy, 0, 0, 1], np.float64)
    p = np.array([fx * 1.1, 0, cx + 1, 0, 0, fy * 1.1, cy + 1, 0, 0, 0, 1, 0], np.float64)
    roi = t["sensor_msgs/msg/RegionOfInterest"](x_offset=0, y_offset=0, height=0, width=0, do_rectify=False)
    return t["sensor_msgs/msg/CameraInfo"](header=_header(ts, stamp_ns, "cam_left"), height=height, width=width,
                                           distortion_model="plumb_bob", d=np.zeros(5), k=k, r=np.eye(3).reshape(-1),
                                           p=p, binning_x=0, binning_y=0, roi=roi)


def write_bag(path: Path, frames: Sequence[np.ndarray], encoding: str = "rgb8", storage: str = "sqlite3", *,
              topic: str | None = TOPIC, info_topic: str | None = INFO_TOPIC, stamps_ns: Sequence[int] | None = None,
              raw_encoding: str | None = None, pad: int = 0, extra_topics: Sequence[tuple[str, str]] = (),
              info: dict | None = None) -> Path:
    """A rosbag2 folder at ``path`` with ``frames`` on ``topic`` (None: no image topic), a CameraInfo
    per frame on ``info_topic`` (None: none; ``info``: its keyword arguments) and the empty topics
    ``extra_topics`` (name, type); returns ``path``."""
    from rosbags.rosbag2 import StoragePlugin, Writer

    ts = _typestore()
    kind = "sensor_msgs/msg/CompressedImage" if encoding in ("jpeg", "png") else "sensor_msgs/msg/Image"
    stamps = list(stamps_ns) if stamps_ns is not None else [STAMP0_NS + i * STEP_NS for i in range(len(frames))]
    plugin = StoragePlugin.MCAP if storage == "mcap" else StoragePlugin.SQLITE3
    with Writer(path, version=9, storage_plugin=plugin) as writer:
        for name, msgtype in extra_topics:
            writer.add_connection(name, msgtype, typestore=ts)
        images = writer.add_connection(topic, kind, typestore=ts) if topic is not None else None
        infos = writer.add_connection(info_topic, "sensor_msgs/msg/CameraInfo", typestore=ts) if info_topic else None
        for i, (rgb, stamp) in enumerate(zip(frames, stamps)):
            log_ns = STAMP0_NS + i * STEP_NS  # the recording's own clock: in order
            if infos is not None:
                msg = camera_info(ts, stamp, **(info or {}))
                writer.write(infos, log_ns, ts.serialize_cdr(msg, "sensor_msgs/msg/CameraInfo"))
            if images is not None:
                msg = image_message(ts, rgb, encoding, stamp, raw_encoding=raw_encoding, pad=pad)
                writer.write(images, log_ns + 1, ts.serialize_cdr(msg, kind))
    return path


def bag_file(folder: Path) -> Path:
    """The one storage file (.db3 or .mcap) of a bag folder."""
    (file,) = [p for p in folder.iterdir() if p.suffix in (".db3", ".mcap")]
    return file


def read_by_topic(path: Path, log_time_order: bool = False) -> dict[str, list[tuple[str, int, object]]]:
    """topic -> [(schema name, log time, decoded message)], in file order (or log-time order)."""
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    out: dict[str, list[tuple[str, int, object]]] = {}
    with open(path, "rb") as handle:
        reader = make_reader(handle, decoder_factories=[DecoderFactory()])
        for schema, channel, message, decoded in reader.iter_decoded_messages(log_time_order=log_time_order):
            out.setdefault(channel.topic, []).append((schema.name, message.log_time, decoded))
    return out


def pose_matrix(pose: object) -> np.ndarray:
    """[4, 4] of a decoded geometry_msgs/msg/Pose."""
    from undemon.formats.poses import quaternion_to_rotation

    q, p = pose.orientation, pose.position
    m = np.eye(4)
    m[:3, :3] = quaternion_to_rotation(np.array([q.x, q.y, q.z, q.w]))
    m[:3, 3] = [p.x, p.y, p.z]
    return m


LEFT_TOPIC = "/stereo/left/image_rect"
RIGHT_TOPIC = "/stereo/right/image_rect"


def stereo_info(ts, stamp_ns: int, camera: Sequence[float], width: int, height: int, tx: float):
    """A rectified camera's CameraInfo: K of ``camera`` (fx, fy, cx, cy), P = [K | (tx, 0, 0)]."""
    t = ts.types
    fx, fy, cx, cy = camera
    k = np.array([fx, 0, cx, 0, fy, cy, 0, 0, 1], np.float64)
    p = np.array([fx, 0, cx, tx, 0, fy, cy, 0, 0, 0, 1, 0], np.float64)
    roi = t["sensor_msgs/msg/RegionOfInterest"](x_offset=0, y_offset=0, height=0, width=0, do_rectify=False)
    return t["sensor_msgs/msg/CameraInfo"](header=_header(ts, stamp_ns, "stereo"), height=height, width=width,
                                           distortion_model="plumb_bob", d=np.zeros(5), k=k, r=np.eye(3).reshape(-1),
                                           p=p, binning_x=0, binning_y=0, roi=roi)


def write_stereo_bag(path: Path, lefts: Sequence[np.ndarray], rights: Sequence[np.ndarray],
                     camera: Sequence[float], baseline_m: float, storage: str = "sqlite3", *,
                     left_stamps: Sequence[int] | None = None, right_stamps: Sequence[int] | None = None,
                     right_tx: float | None = None, right_info: bool = True, raw_encoding: str | None = None) -> Path:
    """A rosbag2 folder of a rectified stereo pair: ``lefts`` on ``LEFT_TOPIC`` and ``rights`` on
    ``RIGHT_TOPIC`` (RGB uint8), each with its CameraInfo beside it (the right one's P[0,3] =
    -fx * ``baseline_m``, or ``right_tx``; ``right_info`` False: none; ``raw_encoding``: another
    encoding named in the messages); returns ``path``."""
    from rosbags.rosbag2 import StoragePlugin, Writer

    ts = _typestore()
    plugin = StoragePlugin.MCAP if storage == "mcap" else StoragePlugin.SQLITE3
    h, w = lefts[0].shape[:2]
    stamps_l = list(left_stamps) if left_stamps is not None else [STAMP0_NS + i * STEP_NS for i in range(len(lefts))]
    stamps_r = list(right_stamps) if right_stamps is not None else stamps_l[: len(rights)]
    tx = -camera[0] * baseline_m if right_tx is None else right_tx
    image = "sensor_msgs/msg/Image"
    info = "sensor_msgs/msg/CameraInfo"
    with Writer(path, version=9, storage_plugin=plugin) as writer:
        topics = {"l": writer.add_connection(LEFT_TOPIC, image, typestore=ts),
                  "li": writer.add_connection("/stereo/left/camera_info", info, typestore=ts),
                  "r": writer.add_connection(RIGHT_TOPIC, image, typestore=ts)}
        if right_info:
            topics["ri"] = writer.add_connection("/stereo/right/camera_info", info, typestore=ts)
        for side, frames, stamps, shift in (("l", lefts, stamps_l, 0.0), ("r", rights, stamps_r, tx)):
            for i, (rgb, stamp) in enumerate(zip(frames, stamps)):
                log_ns = STAMP0_NS + i * STEP_NS + (1 if side == "r" else 0)
                if side + "i" in topics:
                    writer.write(topics[side + "i"], log_ns, ts.serialize_cdr(
                        stereo_info(ts, stamp, camera, w, h, shift), info))
                msg = image_message(ts, rgb, "rgb8", stamp, frame_id=f"stereo_{side}", raw_encoding=raw_encoding)
                writer.write(topics[side], log_ns, ts.serialize_cdr(msg, image))
    return path
