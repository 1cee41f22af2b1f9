"""A ROS 2 bag (rosbag2) as a frame source: the images of one topic, in order, with their stamps
and the camera recorded beside them.

``RosBag(path, topic)`` reads a rosbag2 folder (``metadata.yaml`` beside its ``.db3`` or ``.mcap``
files) or a single ``.db3`` / ``.mcap`` file with ``rosbags`` (the ``ros`` extra: the ROS 2
message definitions in pure Python, no ROS installation). One image topic is read:

* ``sensor_msgs/msg/Image`` with the encodings ``ENCODINGS``: rgb8, bgr8 (to RGB), mono8 (gray)
  and mono16, which is taken as using the full 16-bit range and mapped to 8 bits as the runtime
  maps every 16-bit image (v x 255 / 65535, rounded: ``undemon.preprocess.to_rgb8``), so that the
  networks see the 8-bit levels they were trained on (a camera that fills only the low 12 bits
  gives a dark image);
* ``sensor_msgs/msg/CompressedImage`` in jpeg or png (``COMPRESSED_FORMATS``), decoded as image
  files are (``undemon.formats.image.decode_image``).

The frames (``BagFrame``) are named ``STEM_000000``, ... (``STEM``: the bag's file or folder name
without its suffix; the number is the message's position on the topic), with ``path`` the bag (as
a video's frames have the video), ``timestamp`` the header stamp in seconds (the time the bag
recorded the message where the stamp is zero) and the header's ``frame_id``. Stamps that go
backwards are refused, naming the frame.

The camera: the first ``sensor_msgs/msg/CameraInfo`` of ``camera_info_topic``, by default the
topic beside the images (``/cam/left/image_raw`` -> ``/cam/left/camera_info``; a CompressedImage
topic ``/cam/image_raw/compressed`` -> ``/cam/camera_info``) when the bag has it: P for a
rectified image (a topic named ``image_rect...``), else K; the distortion D is not undone. It is
the input's ``recorded`` camera (``undemon.runtime.intrinsics.InputCamera``): the flags win over
it, and it wins over the training camera.

``is_bag`` recognises a bag by its path, ``with_bags`` gives ``undemon-infer depth``'s inputs with
the bags among them read as ``RosBag``. Bad bags are one BadInputError line each.
"""

from __future__ import annotations

import contextlib
import functools
import os
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from undemon.camera import Camera
from undemon.errors import BadInputError, first_line
from undemon.formats.image import decode_image
from undemon.formats.image_check import JPEG_MAGIC, PNG_MAGIC, check_pixel_count
from undemon.preprocess import to_unit_float
from undemon.runtime.intrinsics import InputCamera
from undemon.runtime.sources import CameraRule, Frame, FrameSource, InputItem, Inputs, _Many
from undemon.wording import install_hint

__all__ = ["BAG_SUFFIXES", "IMAGE_TYPE", "COMPRESSED_TYPE", "CAMERA_INFO_TYPE", "ENCODINGS", "COMPRESSED_FORMATS",
           "BagFrame", "RosBag", "InputChain", "is_bag", "with_bags", "camera_info_beside", "ros_typestore",
           "first_message", "image_topics", "listed"]

#: single-file bags: the two rosbag2 storage formats
BAG_SUFFIXES = (".db3", ".mcap")
IMAGE_TYPE = "sensor_msgs/msg/Image"
COMPRESSED_TYPE = "sensor_msgs/msg/CompressedImage"
CAMERA_INFO_TYPE = "sensor_msgs/msg/CameraInfo"
#: Image encodings read: (channels, bytes per channel)
ENCODINGS = {"rgb8": (3, 1), "bgr8": (3, 1), "mono8": (1, 1), "mono16": (1, 2)}
COMPRESSED_FORMATS = ("jpeg", "png")
#: topics named in one message at most
_LISTED = 8


def _supported() -> str:
    return f"supported: Image {', '.join(ENCODINGS)}; CompressedImage {', '.join(COMPRESSED_FORMATS)}"


def is_bag(path: str | os.PathLike[str]) -> bool:
    """Whether ``path`` is a ROS 2 bag: a folder with a ``metadata.yaml``, or a ``.db3`` / ``.mcap`` file."""
    p = Path(path)
    if p.is_dir():
        return (p / "metadata.yaml").is_file()
    return p.is_file() and p.suffix.lower() in BAG_SUFFIXES


@functools.lru_cache(maxsize=1)
def ros_typestore() -> Any:
    """rosbags' ROS 2 message types (the sensor_msgs of Humble, the same in later releases);
    BadInputError with the install line when rosbags is missing."""
    try:
        from rosbags.typesys import Stores, get_typestore
    except ImportError:
        raise BadInputError(f"ROS 2 bags need the rosbags package: {install_hint('ros')}") from None
    return get_typestore(Stores.ROS2_HUMBLE)


@contextlib.contextmanager
def _reader(path: Path) -> Iterator[Any]:
    """An open rosbags reader of ``path`` (BadInputError for a bag that cannot be opened)."""
    ros_typestore()  # the install line first, when rosbags is missing
    from rosbags.rosbag2 import Reader

    if not path.exists():
        raise BadInputError(f"{path}: bag not found")
    if path.is_file() and path.stat().st_size == 0:
        raise BadInputError(f"{path}: bag file is empty (0 bytes)")
    try:
        reader = Reader(path)
        reader.open()
    except Exception as exc:  # noqa: BLE001 - rosbags' ReaderError, sqlite3 and OS errors: one line
        raise BadInputError(f"{path}: not a readable ROS 2 bag (truncated or corrupt?): {first_line(exc)}") from None
    try:
        yield reader
    finally:
        with contextlib.suppress(Exception):
            reader.close()


def _listed(topics: Sequence[str]) -> str:
    shown = ", ".join(topics[:_LISTED])
    return shown + (f", ... ({len(topics)} in all)" if len(topics) > _LISTED else "")


def camera_info_beside(topic: str, compressed: bool = False) -> str:
    """The CameraInfo topic beside the image topic ``topic``: ``/cam/left/image_raw`` ->
    ``/cam/left/camera_info`` (``compressed``: ``/cam/image_raw/compressed`` -> ``/cam/camera_info``)."""
    base = topic.rstrip("/")
    if compressed and base.rsplit("/", 1)[-1] == "compressed":
        base = base.rsplit("/", 1)[0]
    return f"{base.rsplit('/', 1)[0]}/camera_info"


@dataclass(frozen=True)
class BagFrame(Frame):
    """A frame of a bag: a ``Frame`` with its header's exact stamp (ns) and ``frame_id``."""

    stamp_ns: int = 0
    frame_id: str = ""


@dataclass(frozen=True)
class _Intrinsics:
    """What a CameraInfo says: pixels at ``width`` x ``height`` (0: the image's size)."""

    fx: float
    fy: float
    cx: float
    cy: float
    width: int
    height: int
    source: str

    def camera(self, width: int, height: int) -> Camera:
        """The camera (its size the recorded one, else the image's ``width`` x ``height``)."""
        w, h = (self.width, self.height) if self.width > 0 and self.height > 0 else (width, height)
        return Camera(self.fx, self.fy, self.cx, self.cy, int(w), int(h), source=self.source)


@dataclass(frozen=True)
class _Plan:
    """A bag's checked topics: the image topic, its message type and count, the CameraInfo read."""

    topic: str
    msgtype: str
    count: int
    intrinsics: _Intrinsics | None


def _intrinsics(info: Any, rectified: bool, source: str) -> _Intrinsics | None:
    """fx, fy, cx, cy of a CameraInfo (P for a rectified image, else K; the other where the first
    is zero); None for an uncalibrated camera (both zero) or values that are not finite."""
    k = np.asarray(info.k, np.float64).reshape(-1)
    p = np.asarray(info.p, np.float64).reshape(-1)
    from_k = (k[0], k[4], k[2], k[5]) if k.size == 9 else (0.0,) * 4
    from_p = (p[0], p[5], p[2], p[6]) if p.size == 12 else (0.0,) * 4
    for fx, fy, cx, cy in (from_p, from_k) if rectified else (from_k, from_p):
        if np.isfinite((fx, fy, cx, cy)).all() and fx > 0 and fy > 0:
            return _Intrinsics(float(fx), float(fy), float(cx), float(cy), int(info.width), int(info.height), source)
    return None


def _to_8bit(image: np.ndarray) -> np.ndarray:
    """uint16 -> uint8 over the full 16-bit range (v x 255 / 65535, rounded: ``to_rgb8``'s rule)."""
    return np.clip(np.rint(to_unit_float(image) * 255.0), 0, 255).astype(np.uint8)


def _raw_image(msg: Any, where: str) -> np.ndarray:
    """RGB (H, W, 3) or gray (H, W) uint8 of a ``sensor_msgs/msg/Image``."""
    encoding = str(msg.encoding)
    if encoding not in ENCODINGS:
        raise BadInputError(f"{where}: image encoding {encoding!r} is not supported ({_supported()})")
    channels, size = ENCODINGS[encoding]
    h, w, step = int(msg.height), int(msg.width), int(msg.step)
    if h < 1 or w < 1:
        raise BadInputError(f"{where}: image is {w}x{h} pixels (empty)")
    check_pixel_count(w, h, where)
    row = w * channels * size
    data = np.asarray(msg.data, np.uint8).reshape(-1)
    if step < row or data.size < step * h:
        raise BadInputError(f"{where}: image data holds {data.size} bytes; a {w}x{h} {encoding} image needs "
                            f"step x height = {max(step, row)} x {h}")
    rows = data[: step * h].reshape(h, step)[:, :row]
    if size == 2:
        dtype = np.dtype(">u2" if msg.is_bigendian else "<u2")
        return _to_8bit(np.ascontiguousarray(rows).view(dtype).reshape(h, w).astype(np.uint16))
    if channels == 1:
        return np.array(rows)
    image = rows.reshape(h, w, 3)
    return np.array(image[:, :, ::-1] if encoding == "bgr8" else image)


def _compressed_image(msg: Any, where: str) -> np.ndarray:
    """RGB (H, W, 3) or gray (H, W) uint8 of a ``sensor_msgs/msg/CompressedImage`` (jpeg or png;
    16-bit PNGs mapped to 8 bits as mono16)."""
    fmt = str(msg.format)
    data = np.asarray(msg.data, np.uint8).tobytes()
    low = fmt.lower().replace(" ", "")
    if "compresseddepth" in low:
        kind = None
    elif "jpeg" in low or "jpg" in low:
        kind = "jpeg"
    elif "png" in low:
        kind = "png"
    elif not low:  # no format given: by the data's magic bytes
        kind = "png" if data.startswith(PNG_MAGIC) else "jpeg" if data.startswith(JPEG_MAGIC) else None
    else:
        kind = None
    if kind is None:
        raise BadInputError(f"{where}: compressed image format {fmt!r} is not supported ({_supported()})")
    image = decode_image(data, where)
    return _to_8bit(image) if image.dtype == np.uint16 else image


class RosBag:
    """The images of one topic of a ROS 2 bag (decoded in order while iterating, as a video's).

    Args:
        path: a rosbag2 folder (with ``metadata.yaml``) or a ``.db3`` / ``.mcap`` file.
        topic: the image topic (None: BadInputError listing the bag's image topics).
        camera_info_topic: the CameraInfo topic (None: ``camera_info_beside(topic)`` when the bag
            has it, else no recorded camera).
    """

    decodes_in_order = True

    def __init__(self, path: str | os.PathLike[str], topic: str | None,
                 camera_info_topic: str | None = None) -> None:
        self.path = Path(path)
        self.topic = topic
        self.camera_info_topic = camera_info_topic
        self._plan: _Plan | None = None

    def open(self) -> _Plan:
        """Check the bag and its topics once (BadInputError naming the bag) and read its CameraInfo."""
        if self._plan is None:
            self._plan = self._read_plan()
        return self._plan

    def _read_plan(self) -> _Plan:
        path = self.path
        with _reader(path) as reader:
            topics = reader.topics
            images = sorted(t for t, info in topics.items() if info.msgtype in (IMAGE_TYPE, COMPRESSED_TYPE))
            if not images:
                held = f"its topics: {_listed(sorted(topics))}" if topics else "it has no topics"
                raise BadInputError(f"{path}: bag has no image topics ({IMAGE_TYPE} or {COMPRESSED_TYPE}); {held}")
            if self.topic is None:
                raise BadInputError(f"{path}: which image topic? Give one with --topic: {_listed(images)}")
            info = topics.get(self.topic)
            if info is None or info.msgtype not in (IMAGE_TYPE, COMPRESSED_TYPE):
                what = "no topic" if info is None else f"topic holds {info.msgtype}, not images:"
                raise BadInputError(f"{path}: {what} {self.topic}; the bag's image topics: {_listed(images)}")
            compressed = info.msgtype == COMPRESSED_TYPE
            intrinsics = self._read_camera(reader, topics, camera_info_beside(self.topic, compressed))
            return _Plan(self.topic, info.msgtype, int(info.msgcount), intrinsics)

    def _read_camera(self, reader: Any, topics: dict[str, Any], beside: str) -> _Intrinsics | None:
        """The intrinsics of the first CameraInfo of the camera topic (None without one)."""
        path, name = self.path, self.camera_info_topic
        infos = sorted(t for t, i in topics.items() if i.msgtype == CAMERA_INFO_TYPE)
        if name is not None and name not in infos:
            listed = f"its CameraInfo topics: {_listed(infos)}" if infos else "it has no CameraInfo topics"
            raise BadInputError(f"{path}: no {CAMERA_INFO_TYPE} topic {name}; {listed}")
        name = name if name is not None else beside if beside in infos else None
        if name is None:
            return None
        try:
            first = next(iter(reader.messages(topics[name].connections)), None)
            message = None if first is None else ros_typestore().deserialize_cdr(first[2], CAMERA_INFO_TYPE)
        except Exception as exc:  # noqa: BLE001 - rosbags' and sqlite3's errors of a corrupt bag: one line
            raise BadInputError(f"{path}: {name}: cannot read its first message: {first_line(exc)}") from None
        if message is None:
            if self.camera_info_topic is not None:
                raise BadInputError(f"{path}: {name} holds no messages")
            return None
        base = self.topic.rstrip("/").removesuffix("/compressed").rsplit("/", 1)[-1] if self.topic else ""
        intrinsics = _intrinsics(message, base.startswith("image_rect"), f"camera_info {name} recorded in {path}")
        if intrinsics is None and self.camera_info_topic is not None:
            raise BadInputError(f"{path}: {name}: the camera is not calibrated (K and P hold no focal length)")
        return intrinsics

    def _input_camera(self, rule: CameraRule, plan: _Plan | None, image: np.ndarray | None) -> InputCamera:
        """The bag's camera rule: the flags, else the recorded camera (at the first image's size)."""
        recorded = None
        if plan is not None and plan.intrinsics is not None and image is not None:
            recorded = plan.intrinsics.camera(image.shape[1], image.shape[0])
        return InputCamera(self.path, rule.flags, None, rule.training, recorded)

    def frames(self, rule: CameraRule, skip_bad: bool = False) -> Iterator[Frame]:
        """The topic's frames in order; a bad bag raises BadInputError, or with ``skip_bad`` yields one
        error frame (a bad message: an error frame for it, and the next messages go on)."""
        try:
            plan = self.open()
        except BadInputError as exc:
            if not skip_bad:
                raise
            yield Frame(self.path.stem, self.path, 0, rule.for_input(None), video_frame=True, error=exc)
            return
        yield from self._frames(plan, rule, skip_bad)

    def _frames(self, plan: _Plan, rule: CameraRule, skip_bad: bool) -> Iterator[Frame]:
        typestore = ros_typestore()
        stem, path = self.path.stem, self.path
        camera: InputCamera | None = None
        previous: tuple[int, str] | None = None
        index = -1
        with _reader(path) as reader:
            messages = iter(reader.messages(reader.topics[plan.topic].connections))
            while True:
                try:
                    item = next(messages, None)
                except Exception as exc:  # noqa: BLE001 - rosbags' and sqlite3's errors of a damaged bag: one line
                    error = BadInputError(f"{path}: bag is truncated or corrupt after {index + 1} messages of "
                                          f"{plan.topic}: {first_line(exc)}")
                    if not skip_bad:
                        raise error from None
                    yield Frame(stem, path, index + 1, rule.for_input(None), video_frame=True, error=error)
                    return
                if item is None:
                    break
                index += 1
                name = f"{stem}_{index:06d}"
                where = f"{path}: {name}"
                try:
                    msg = _deserialize(typestore, item[2], plan.msgtype, where)
                    stamp_ns = _checked_stamp(msg, item[1], previous, where, plan.topic)
                    image = (_compressed_image if plan.msgtype == COMPRESSED_TYPE else _raw_image)(msg, where)
                except BadInputError as exc:
                    if not skip_bad:
                        raise
                    yield BagFrame(name, path, index, camera or self._input_camera(rule, None, None), video_frame=True,
                                   error=exc)
                    continue
                previous = (stamp_ns, name)
                if camera is None:
                    camera = self._input_camera(rule, plan, image)
                yield BagFrame(name, path, index, camera, stamp_ns / 1e9, image, video_frame=True, stamp_ns=stamp_ns,
                               frame_id=str(msg.header.frame_id))
        if index < 0:
            error = BadInputError(f"{path}: topic {plan.topic} holds no messages")
            if not skip_bad:
                raise error
            yield Frame(stem, path, 0, rule.for_input(None), video_frame=True, error=error)

    def count(self, skip_bad: bool = False) -> int:
        """The topic's message count as the bag's index says (an unreadable bag: 1 with ``skip_bad``)."""
        try:
            return max(self.open().count, 1)
        except BadInputError:
            if not skip_bad:
                raise
            return 1

    def items(self) -> list[InputItem]:
        """The bag (its frames are named as a video's)."""
        return [InputItem(self.path, True)]

    def stamps(self) -> list[int]:
        """The header stamps (ns) of the topic's messages in order, without decoding the images;
        BadInputError for a damaged bag, a message that cannot be decoded or stamps that go back."""
        plan = self.open()
        typestore, stem, path = ros_typestore(), self.path.stem, self.path
        stamps: list[int] = []
        previous: tuple[int, str] | None = None
        with _reader(path) as reader:
            try:
                for _conn, log_ns, raw in reader.messages(reader.topics[plan.topic].connections):
                    name = f"{stem}_{len(stamps):06d}"
                    msg = _deserialize(typestore, raw, plan.msgtype, f"{path}: {name}")
                    stamps.append(_checked_stamp(msg, log_ns, previous, f"{path}: {name}", plan.topic))
                    previous = (stamps[-1], name)
            except BadInputError:
                raise
            except Exception as exc:  # noqa: BLE001 - rosbags' and sqlite3's errors of a damaged bag: one line
                raise BadInputError(f"{path}: bag is truncated or corrupt after {len(stamps)} messages of "
                                    f"{plan.topic}: {first_line(exc)}") from None
        return stamps


def _checked_stamp(msg: Any, log_ns: int, previous: tuple[int, str] | None, where: str, topic: str) -> int:
    """A message's header stamp in ns (its record time ``log_ns`` where the stamp is zero);
    BadInputError when it is before the ``previous`` (stamp, frame name)."""
    stamp = msg.header.stamp
    stamp_ns = int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec) or int(log_ns)
    if previous is not None and stamp_ns < previous[0]:
        raise BadInputError(f"{where}: stamp {stamp_ns / 1e9:.9f} s is before the previous frame {previous[1]}'s "
                            f"{previous[0] / 1e9:.9f} s (the stamps of {topic} go backwards)")
    return stamp_ns


def image_topics(path: str | os.PathLike[str]) -> list[str]:
    """The image topics (Image or CompressedImage) of the bag ``path``, sorted; BadInputError for an
    unreadable bag."""
    with _reader(Path(path)) as reader:
        return sorted(t for t, info in reader.topics.items() if info.msgtype in (IMAGE_TYPE, COMPRESSED_TYPE))


def listed(topics: Sequence[str]) -> str:
    """Topics for a message: the first few, and how many in all."""
    return _listed(topics)


def first_message(path: str | os.PathLike[str], topic: str, msgtype: str) -> Any | None:
    """The first message of ``topic`` (of ``msgtype``) of the bag ``path``, decoded; None when the bag
    has no such topic or it holds no messages. BadInputError for an unreadable bag."""
    bag = Path(path)
    with _reader(bag) as reader:
        info = reader.topics.get(topic)
        if info is None or info.msgtype != msgtype:
            return None
        try:
            first = next(iter(reader.messages(info.connections)), None)
        except Exception as exc:  # noqa: BLE001 - rosbags' and sqlite3's errors of a corrupt bag: one line
            raise BadInputError(f"{bag}: {topic}: cannot read its first message: {first_line(exc)}") from None
        return None if first is None else _deserialize(ros_typestore(), first[2], msgtype, f"{bag}: {topic}")


def _deserialize(typestore: Any, raw: bytes, msgtype: str, where: str) -> Any:
    """A message of ``msgtype`` from its CDR bytes (BadInputError naming ``where``)."""
    try:
        return typestore.deserialize_cdr(raw, msgtype)
    except Exception as exc:  # noqa: BLE001 - rosbags' deserializer on damaged bytes: struct, index errors
        raise BadInputError(f"{where}: {msgtype} message cannot be decoded: {first_line(exc)}") from None


class InputChain(_Many):
    """Frame sources in turn (image files, videos and bags, in the order given): ``undemon.runtime.sources``'
    chain of inputs over any sources."""

    def __init__(self, parts: Sequence[FrameSource]) -> None:
        self.leaves = list(parts)

    @property
    def parts(self) -> list[FrameSource]:
        """The sources, in order."""
        return self.leaves


def with_bags(paths: Sequence[str | os.PathLike[str]], topic: str | None = None,
              camera_info_topic: str | None = None) -> FrameSource:
    """``undemon-infer depth``'s inputs: ``Inputs(paths)`` when no path is a bag (``is_bag``), else
    the same inputs in order with each bag read as a ``RosBag`` of ``topic`` (each input once).

    Every bag is checked here, before any work: BadInputError naming it (no such topic, no image
    topics, an unreadable bag, ...).
    """
    if not any(is_bag(p) for p in paths):
        return Inputs(paths)
    parts: list[FrameSource] = []
    seen: set[Path] = set()
    for raw in paths:
        leaves: list[Any] = [RosBag(raw, topic, camera_info_topic)] if is_bag(raw) else Inputs([raw]).leaves
        for leaf in leaves:
            key = leaf.path.resolve()
            if key not in seen:
                seen.add(key)
                if isinstance(leaf, RosBag):
                    leaf.open()
                parts.append(leaf)
    return InputChain(parts)
