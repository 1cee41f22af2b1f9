"""Frame sources: where a run's frames come from, in order, each with its camera rule.

A source yields ``Frame`` objects (``FrameSource.frames``): the name its outputs take, the file it
came from, its index in that input, its timestamp when known and the camera of its input
(``undemon.runtime.intrinsics.InputCamera``, decided once per input: the flags win, else a
calibration file where the KITTI layouts or a plain stereo folder put it, else the model's
training camera fitted to the image). The job runner (``undemon.runtime.job``) takes any source.

Single inputs: ``ImageFile``, ``VideoFile``. Many inputs (``undemon-infer depth PATHS``):
``Folder``, ``Glob`` and ``Inputs`` (files, folders and patterns, in order, without duplicates).
Sequences (odometry, ``Model.odometry``): ``FrameFolder`` (any folder of frames, natural order),
``KittiSequence`` (KITTI odometry ``SEQ/image_2`` or raw ``DRIVE/image_02/data``), ``PlainRig``
(a plain stereo folder's ``left/``); ``open_source`` picks one for a path, and
``undemon.runtime.inputs.open_sequence`` also takes a ROS 2 bag (``undemon.runtime.bag.RosBag``). ``EveryNth``:
every n-th frame of a source (``--frame-step``). ``FrameList``: frames a program holds (arrays or
paths, ``Model.odometry``).

A new input is one more class with ``frames``, ``count``, ``items`` and ``decodes_in_order`` (a
bag decodes its messages in order, as a video does) and its test; no job changes.

Which files are frames and their (natural) order: ``undemon.formats.sequence``.
"""

from __future__ import annotations

import glob
import os
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, replace
from itertools import islice
from pathlib import Path
from typing import Protocol

import cv2
import numpy as np

from undemon.camera import Camera
from undemon.errors import BadInputError
from undemon.formats.sequence import (
    IMAGE_SUFFIXES,
    VIDEO_SUFFIXES,
    frame_folder,
    is_image_file,
    is_video_file,
    list_folder_images,
    natural_key,
    read_times,
)
from undemon.runtime.image import read_image
from undemon.runtime.intrinsics import CameraFlags, InputCamera
from undemon.wording import counted

__all__ = ["Frame", "CameraRule", "FrameSource", "InputItem", "ImageFile", "VideoFile", "VideoReader", "Folder",
           "Glob", "Inputs", "FrameFolder", "KittiSequence", "PlainRig", "FrameList", "EveryNth",
           "FrameSequence", "open_source"]


@dataclass(frozen=True)
class CameraRule:
    """What decides each input's camera: the flags (None: none given) and the model's training
    camera (any resolution: fitted to each image)."""

    flags: CameraFlags | None
    training: Camera

    def for_input(self, path: Path | None) -> InputCamera:
        """The camera of the input ``path`` (its calibration file searched once, here)."""
        return InputCamera.find(path, self.flags, self.training)


@dataclass(frozen=True)
class Frame:
    """One frame of a source.

    Attributes:
        name: the stem its outputs take (a file's stem; a video's frames ``STEM_000000``, ...).
        path: the file it comes from (the image, or the video).
        index: its position in its input (0 for an image file; the frame number in a video or sequence).
        camera: its input's camera rule (``camera.at(width, height)``).
        timestamp: seconds, when the input says (``times.txt``, a video's frame rate); else None.
        image: the decoded frame, RGB uint8 (H, W, 3) (or gray (H, W)); None: still to read from ``path``.
        video_frame: whether it was decoded from a video (``path`` is the video).
        error: the input could not be opened (kept only with ``skip_bad``; no image then).
    """

    name: str
    path: Path
    index: int
    camera: InputCamera
    timestamp: float | None = None
    image: np.ndarray | None = None
    video_frame: bool = False
    error: BadInputError | None = None

    def read(self) -> np.ndarray:
        """The frame's pixels (decoding ``path`` when not decoded yet; BadInputError naming it)."""
        return self.image if self.image is not None else read_image(self.path)

    @property
    def label(self) -> str:
        """How messages name the frame before it is decoded: the image file, or the video's frame."""
        return self.name if self.video_frame else str(self.path)


class FrameSource(Protocol):
    """Frames in order: what the job runner reads."""

    #: frames are decoded while iterating (a video): one decoding thread, in order
    decodes_in_order: bool

    def frames(self, rule: CameraRule, skip_bad: bool = False) -> Iterator[Frame]:
        """The frames in order. An input that cannot be opened raises BadInputError naming it, or
        with ``skip_bad`` yields one ``Frame`` with ``error`` set."""
        ...

    def count(self, skip_bad: bool = False) -> int:
        """How many frames ``frames`` yields (a video's count: its container's estimate)."""
        ...

    def items(self) -> list[InputItem]:
        """The input files, in order (what outputs are planned against)."""
        ...


@dataclass(frozen=True)
class InputItem:
    """One input file: an image file, or a video whose frames are processed in turn."""

    path: Path
    is_video: bool = False


class ImageFile:
    """One image file (read when its frame is decoded, on a decoding thread)."""

    decodes_in_order = False

    def __init__(self, path: str | os.PathLike[str]) -> None:
        self.path = Path(path)

    def frames(self, rule: CameraRule, skip_bad: bool = False) -> Iterator[Frame]:
        """The image's one frame, named by its stem."""
        yield Frame(self.path.stem, self.path, 0, rule.for_input(self.path))

    def count(self, skip_bad: bool = False) -> int:
        """1."""
        return 1

    def items(self) -> list[InputItem]:
        """The file."""
        return [InputItem(self.path, False)]


class VideoReader:
    """Frames of a video file (anything OpenCV reads) as RGB uint8 arrays; of a side-by-side stereo
    video (``side_by_side: 1`` in the ``calib.yaml`` beside it), the left half of each frame."""

    def __init__(self, path: str | os.PathLike[str]) -> None:
        self.path = Path(path)
        if not self.path.is_file():
            raise BadInputError(f"{self.path}: video not found")
        if self.path.stat().st_size == 0:
            raise BadInputError(f"{self.path}: video file is empty (0 bytes)")
        cap = cv2.VideoCapture(str(self.path))
        ok = cap.isOpened()
        self.frame_count = int(cap.get(cv2.CAP_PROP_FRAME_COUNT)) if ok else 0
        self.fps = float(cap.get(cv2.CAP_PROP_FPS)) if ok else 0.0
        cap.release()
        if not ok:
            raise BadInputError(f"{self.path}: not a readable video")
        from undemon.formats.stereo_calib import side_by_side_calibration

        self.side_by_side = side_by_side_calibration(self.path) is not None

    def __iter__(self) -> Iterator[np.ndarray]:
        cap = cv2.VideoCapture(str(self.path))
        try:
            n = 0
            while True:
                ok, frame = cap.read()
                if not ok:
                    break
                n += 1
                if self.side_by_side:
                    frame = frame[:, : frame.shape[1] // 2]
                yield cv2.cvtColor(frame, cv2.COLOR_BGR2RGB) if frame.ndim == 3 else frame
            if n == 0:
                raise BadInputError(f"{self.path}: video has no decodable frames")
        finally:
            cap.release()


class VideoFile:
    """A video's frames, named ``STEM_000000``, ... (decoded in order while iterating); their
    timestamps from the video's frame rate when it has one."""

    decodes_in_order = True

    def __init__(self, path: str | os.PathLike[str]) -> None:
        self.path = Path(path)
        self._reader: VideoReader | None = None

    def open(self) -> VideoReader:
        """The video's reader (opened once; BadInputError for a missing, empty or unreadable video)."""
        if self._reader is None:
            self._reader = VideoReader(self.path)
        return self._reader

    def frames(self, rule: CameraRule, skip_bad: bool = False) -> Iterator[Frame]:
        """The decoded frames; an unreadable video raises, or with ``skip_bad`` yields one error frame."""
        try:
            reader = self.open()
            camera = rule.for_input(self.path)
            for i, image in enumerate(reader):
                stamp = i / reader.fps if reader.fps > 0 else None
                yield Frame(f"{self.path.stem}_{i:06d}", self.path, i, camera, stamp, image, video_frame=True)
        except BadInputError as exc:
            if not skip_bad:
                raise
            yield Frame(self.path.stem, self.path, 0, rule.for_input(None), video_frame=True, error=exc)

    def count(self, skip_bad: bool = False) -> int:
        """The container's frame-count estimate (an unreadable video: 1 with ``skip_bad``)."""
        try:
            return self.open().frame_count
        except BadInputError:
            if not skip_bad:
                raise
            return 1

    def items(self) -> list[InputItem]:
        """The video."""
        return [InputItem(self.path, True)]


Leaf = ImageFile | VideoFile


def _leaf(path: Path) -> Leaf:
    return VideoFile(path) if is_video_file(path) else ImageFile(path)


class _Many:
    """Frames of several sources in turn (``leaves``: single inputs, or any frame sources)."""

    leaves: list[Leaf] | list[FrameSource]

    @property
    def decodes_in_order(self) -> bool:
        """True when any input decodes in order (a video, a bag: one decoding thread)."""
        return any(leaf.decodes_in_order for leaf in self.leaves)

    def frames(self, rule: CameraRule, skip_bad: bool = False) -> Iterator[Frame]:
        """Each input's frames in turn."""
        for leaf in self.leaves:
            yield from leaf.frames(rule, skip_bad)

    def count(self, skip_bad: bool = False) -> int:
        """Images plus the (estimated) frames of the videos."""
        return sum(leaf.count(skip_bad) for leaf in self.leaves)

    def items(self) -> list[InputItem]:
        """The input files, in order."""
        return [item for leaf in self.leaves for item in leaf.items()]


class Folder(_Many):
    """A folder's images (natural order) and then its videos; BadInputError when it holds none."""

    def __init__(self, path: str | os.PathLike[str]) -> None:
        p = Path(path)
        found = list_folder_images(p) + sorted((q for q in p.iterdir() if q.is_file() and is_video_file(q)),
                                               key=natural_key)
        if not found:
            raise BadInputError(f"{p}: folder holds no images ({', '.join(IMAGE_SUFFIXES[:4])}, ...)")
        self.path = p
        self.leaves = [_leaf(q) for q in found]


class Glob(_Many):
    """The images and videos a glob pattern matches, by folder and then natural order;
    BadInputError when it matches none."""

    def __init__(self, pattern: str) -> None:
        matches = sorted((Path(m) for m in glob.glob(pattern)), key=lambda q: (str(q.parent), natural_key(q)))
        matches = [m for m in matches if m.is_file() and (is_image_file(m) or is_video_file(m))]
        if not matches:
            raise BadInputError(f"{pattern}: pattern matches no images")
        self.pattern = pattern
        self.leaves = [_leaf(q) for q in matches]


class Inputs(_Many):
    """Files, folders (``Folder``) and glob patterns (``Glob``), in order, each file once.

    A file named on its own is an input whatever its suffix (a video by its suffix, else an image
    to read). Raises BadInputError naming a path that does not exist, matches nothing, or a folder
    without images.
    """

    def __init__(self, paths: Sequence[str | os.PathLike[str]]) -> None:
        self.leaves = []
        seen: set[Path] = set()
        for raw in paths:
            p = Path(raw)
            if p.is_dir():
                parts: list[Leaf] = Folder(p).leaves
            elif p.is_file():
                parts = [_leaf(p)]
            elif glob.has_magic(str(raw)):
                parts = Glob(str(raw)).leaves
            else:
                raise BadInputError(f"{p}: input not found")
            for leaf in parts:
                key = leaf.path.resolve()
                if key not in seen:
                    seen.add(key)
                    self.leaves.append(leaf)
        if not self.leaves:
            raise BadInputError("no input images")

    @classmethod
    def of_items(cls, items: Sequence[InputItem]) -> Inputs:
        """The inputs of ``items`` as they are (no expansion; a video by ``is_video``)."""
        inputs = cls.__new__(cls)
        inputs.leaves = [VideoFile(i.path) if i.is_video else ImageFile(i.path) for i in items]
        return inputs


class FrameFolder:
    """An ordered sequence of frame files (natural order) with the folder ``root`` where its
    ``times.txt`` and its calibration are looked for; one camera rule for the whole sequence (the
    first frame's)."""

    decodes_in_order = False

    def __init__(self, source: Path, files: list[Path], root: Path) -> None:
        self.source, self.files, self.root = source, files, root

    @property
    def length(self) -> int:
        """Number of frames."""
        return len(self.files)

    def timestamps(self) -> np.ndarray | None:
        """Seconds per frame from ``root/times.txt`` (None without one); BadInputError when it lists
        fewer lines than there are frames."""
        times = self.root / "times.txt"
        if not times.is_file():
            return None
        values = read_times(times)
        if len(values) < self.length:
            raise BadInputError(f"{times}: {counted(len(values), 'timestamp')} for {counted(self.length, 'frame')}")
        return values

    def frames(self, rule: CameraRule, skip_bad: bool = False) -> Iterator[Frame]:
        """The frames in order, named by their stems, with their timestamps when known."""
        stamps = self.timestamps()
        camera = rule.for_input(self.files[0])
        for i, f in enumerate(self.files):
            yield Frame(f.stem, f, i, camera, None if stamps is None else float(stamps[i]))

    def count(self, skip_bad: bool = False) -> int:
        """Number of frames."""
        return self.length

    def items(self) -> list[InputItem]:
        """The frame files."""
        return [InputItem(f, False) for f in self.files]

    def frame_name(self, index: int) -> str:
        """File stem of frame ``index``."""
        return self.files[index].stem


class KittiSequence(FrameFolder):
    """A KITTI odometry sequence ``SEQ`` (frames in ``SEQ/image_2``, ``SEQ/calib.txt``,
    ``SEQ/times.txt``) or a KITTI raw drive ``DATE/DRIVE`` (frames in ``image_02/data``, the
    calibration ``DATE/calib_cam_to_cam.txt``)."""


class PlainRig(FrameFolder):
    """A plain stereo folder ``DIR``: its ``left/`` frames, ``DIR/calib.yaml`` (or the one a folder up,
    shared by drives) and ``DIR/times.txt``."""


class FrameList:
    """Frames in time order that a program holds: arrays (RGB (H, W, 3), grey, RGBA) or image paths
    (decoded on the decoding threads); one camera for all: the rule's flags, else ``camera`` (the
    program's, any size of the frames' aspect ratio), else the training camera (no calibration file
    is searched). Frames are named by a path's stem or the array's index."""

    decodes_in_order = False

    def __init__(self, frames: Sequence[np.ndarray | str | os.PathLike[str]], camera: Camera | None = None) -> None:
        self.items_, self.camera = list(frames), camera

    @property
    def length(self) -> int:
        """Number of frames."""
        return len(self.items_)

    def frames(self, rule: CameraRule, skip_bad: bool = False) -> Iterator[Frame]:
        """The frames in order (no timestamps)."""
        camera = InputCamera(None, rule.flags, None, rule.training, self.camera)
        for i, f in enumerate(self.items_):
            if isinstance(f, np.ndarray):
                yield Frame(str(i), Path(f"frame {i}"), i, camera, image=f)
            else:
                yield Frame(Path(f).stem, Path(f), i, camera)

    def count(self, skip_bad: bool = False) -> int:
        """Number of frames."""
        return self.length

    def items(self) -> list[InputItem]:
        """The frame files (arrays have none)."""
        return [InputItem(Path(f)) for f in self.items_ if not isinstance(f, np.ndarray)]

    def timestamps(self) -> None:
        """No timestamps."""
        return None


class EveryNth:
    """Every ``step``-th frame of ``source`` (its frames 0, step, 2 step, ...), renumbered 0, 1, ...
    in order and keeping their names and timestamps: a high frame rate thinned out
    (``--frame-step``). A frame left out is not decoded where the source defers decoding (files);
    a video or a bag still decodes it."""

    def __init__(self, source: FrameSource, step: int) -> None:
        if int(step) < 1:
            raise BadInputError(f"--frame-step must be >= 1, got {step}")
        self.source, self.step = source, int(step)

    @property
    def decodes_in_order(self) -> bool:
        """The source's."""
        return self.source.decodes_in_order

    def frames(self, rule: CameraRule, skip_bad: bool = False) -> Iterator[Frame]:
        """The kept frames (an error frame of the source is passed on as it is)."""
        kept = 0
        for position, frame in enumerate(self.source.frames(rule, skip_bad)):
            if frame.error is not None:
                yield frame
            elif position % self.step == 0:
                yield replace(frame, index=kept)
                kept += 1

    def count(self, skip_bad: bool = False) -> int:
        """The source's count divided by the step, rounded up."""
        return -(-self.source.count(skip_bad) // self.step)

    def items(self) -> list[InputItem]:
        """The source's input files."""
        return self.source.items()

    def timestamps(self) -> np.ndarray | None:
        """The kept frames' timestamps from the source's ``times.txt`` (None without one)."""
        stamps = getattr(self.source, "timestamps", lambda: None)()
        return None if stamps is None else stamps[:: self.step]


@dataclass
class FrameSequence:
    """A sequence source seen as frame arrays in order (what the odometry job and
    ``Model.odometry`` iterate).

    Attributes:
        source: the folder, video file or bag.
        files: frame files (empty for a video or a bag).
        video: the reader for a video, else None.
        length: number of frames (a video's count is the container's estimate; a bag's, its index's).
        root: the folder where ``times.txt`` and ``calib.txt`` are looked for.
        frame_source: the ``FrameSource`` behind it (``open_source``, a ``RosBag``; ``EveryNth`` of
            one after ``every``).
        step: every ``step``-th frame of the source is kept (``every``).
    """

    source: Path
    files: list[Path]
    video: VideoReader | None
    length: int
    root: Path
    frame_source: FrameSource
    step: int = 1

    @property
    def base(self) -> FrameSource:
        """The source of every frame (``frame_source`` without ``every``'s thinning)."""
        return self.frame_source.source if isinstance(self.frame_source, EveryNth) else self.frame_source

    def __iter__(self) -> Iterator[np.ndarray]:
        if self.video is not None:
            yield from islice(self.video, 0, None, self.step)
        elif self.files:
            for f in self.files:
                yield read_image(f)
        else:  # a bag: its decoded frames (the camera is not needed here)
            rule = CameraRule(None, Camera(1.0, 1.0, 0.5, 0.5, 1, 1, source="none"))
            for frame in self.frame_source.frames(rule):
                yield frame.read()

    def every(self, step: int) -> FrameSequence:
        """Every ``step``-th frame (``EveryNth``; 1: this sequence)."""
        if int(step) == 1:
            return self
        thinned = EveryNth(self.frame_source, step)
        return replace(self, files=self.files[:: thinned.step], length=-(-self.length // thinned.step),
                       frame_source=thinned, step=self.step * thinned.step)

    def check_frame_count(self, count: int, what: str | os.PathLike[str]) -> None:
        """Raise BadInputError when ``what`` (ground-truth poses, say) lists ``count`` frames and this
        folder holds another number. A video's count is the container's estimate: not checked here."""
        if self.files and count != self.length:
            raise BadInputError(f"{what}: {counted(count, 'pose')}, but {self.source} has "
                                f"{counted(self.length, 'frame')} "
                                "(the ground truth must list the same frames)")

    def frame_name(self, index: int) -> str:
        """File stem of frame ``index`` (``%06d`` for videos and bags)."""
        return self.files[index].stem if self.files else f"{index:06d}"

    @classmethod
    def open(cls, path: str | os.PathLike[str]) -> FrameSequence:
        """The sequence at ``path`` (``open_source``; a video's reader opened at once). A ROS 2 bag:
        ``undemon.runtime.inputs.open_sequence``."""
        src = open_source(path)
        if isinstance(src, VideoFile):
            video = src.open()
            return cls(src.path, [], video, video.frame_count, src.path.parent, src)
        return cls(src.source, src.files, None, src.length, src.root, src)


def open_source(path: str | os.PathLike[str]) -> FrameFolder | VideoFile:
    """The sequence at ``path``: a KITTI odometry sequence or raw drive (``KittiSequence``), a plain
    stereo folder (``PlainRig``), any folder of frames (``FrameFolder``) or a video file (``VideoFile``).

    Raises BadInputError when the path is missing or holds no frames (a folder of plain drives:
    naming them, so that one is given).
    """
    p = Path(path)
    if p.is_file():
        if not is_video_file(p):
            raise BadInputError(f"{p}: not a folder of frames or a video file ({', '.join(VIDEO_SUFFIXES[:4])}, ...)")
        return VideoFile(p)
    if not p.is_dir():
        raise BadInputError(f"{p}: sequence folder not found")
    folder = frame_folder(p)
    files = list_folder_images(folder)
    if not files:
        drives = sorted(d.name for d in p.iterdir() if d.is_dir() and (d / "left").is_dir())
        if drives:  # a plain stereo folder of several drives
            raise BadInputError(f"{p}: holds {len(drives)} drives ({', '.join(drives[:3])}"
                                f"{', ...' if len(drives) > 3 else ''}), no frames of its own: give one drive, "
                                f"e.g. {p / drives[0]}")
        raise BadInputError(f"{folder}: folder holds no frames (images)")
    kind = FrameFolder if folder == p else PlainRig if folder.name == "left" else KittiSequence
    return kind(p, files, p)
