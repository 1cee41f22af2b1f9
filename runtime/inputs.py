"""Input discovery: image files, folders, globs and videos; frame iterators.

Which files are frames and their (natural) order: ``undemon.formats.sequence``.
"""

from __future__ import annotations

import glob
import os
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np

from undemon.errors import BadInputError
from undemon.wording import counted
from undemon.formats.sequence import (IMAGE_SUFFIXES, VIDEO_SUFFIXES, frame_folder, is_image_file, is_video_file,
                                      list_folder_images, natural_key)
from undemon.runtime.image import read_image

__all__ = ["VIDEO_SUFFIXES", "natural_key", "is_image_file", "is_video_file", "list_folder_images",
           "InputItem", "expand_inputs", "VideoReader", "FrameSequence", "open_sequence"]

@dataclass(frozen=True)
class InputItem:
    """One thing to process: an image file, or a video whose frames are processed in turn."""

    path: Path
    is_video: bool = False


def expand_inputs(paths: Sequence[str | os.PathLike[str]]) -> list[InputItem]:
    """Expand files, folders (their images) and glob patterns into input items, in order, no duplicates.

    Raises BadInputError naming the path when it does not exist, matches nothing, or a folder
    holds no images.
    """
    items: list[InputItem] = []
    seen: set[Path] = set()

    def add(p: Path, explicit: bool) -> None:
        key = p.resolve()
        if key in seen:
            return
        if is_video_file(p):
            items.append(InputItem(p, True))
        elif is_image_file(p) or explicit:
            items.append(InputItem(p, False))
        else:
            return
        seen.add(key)

    for raw in paths:
        p = Path(raw)
        if p.is_dir():
            found = list_folder_images(p) + sorted((q for q in p.iterdir() if q.is_file() and is_video_file(q)),
                                                   key=natural_key)
            if not found:
                raise BadInputError(f"{p}: folder holds no images ({', '.join(IMAGE_SUFFIXES[:4])}, ...)")
            for q in found:
                add(q, False)
        elif p.is_file():
            add(p, True)
        elif glob.has_magic(str(raw)):
            matches = sorted((Path(m) for m in glob.glob(str(raw))), key=lambda q: (str(q.parent), natural_key(q)))
            matches = [m for m in matches if m.is_file() and (is_image_file(m) or is_video_file(m))]
            if not matches:
                raise BadInputError(f"{raw}: pattern matches no images")
            for q in matches:
                add(q, False)
        else:
            raise BadInputError(f"{p}: input not found")
    if not items:
        raise BadInputError("no input images")
    return items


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


@dataclass
class FrameSequence:
    """An ordered image sequence: the frame files of a folder, or a video.

    Attributes:
        source: the folder or video file.
        files: frame files (empty for a video).
        video: the reader for a video, else None.
        length: number of frames (a video's count is the container's estimate).
        root: the folder where ``times.txt`` and ``calib.txt`` are looked for.
    """

    source: Path
    files: list[Path]
    video: VideoReader | None
    length: int
    root: Path

    def __iter__(self) -> Iterator[np.ndarray]:
        if self.video is not None:
            yield from self.video
        else:
            for f in self.files:
                yield read_image(f)

    def check_frame_count(self, count: int, what: str | os.PathLike[str]) -> None:
        """Raise BadInputError when ``what`` (ground-truth poses, say) lists ``count`` frames and this
        folder holds another number. A video's count is the container's estimate: not checked here."""
        if self.files and count != self.length:
            raise BadInputError(f"{what}: {counted(count, 'pose')}, but {self.source} has "
                                f"{counted(self.length, 'frame')} "
                                "(the ground truth must list the same frames)")

    def frame_name(self, index: int) -> str:
        """File stem of frame ``index`` (``%06d`` for videos)."""
        return self.files[index].stem if self.files else f"{index:06d}"


def open_sequence(path: str | os.PathLike[str]) -> FrameSequence:
    """A KITTI odometry sequence folder (``image_2/`` used when present), a KITTI raw drive folder
    (``image_02/data/``), a folder of frames (natural sort) or a video file.

    Raises BadInputError when the path is missing or holds no frames.
    """
    p = Path(path)
    if p.is_file():
        if not is_video_file(p):
            raise BadInputError(f"{p}: not a folder of frames or a video file ({', '.join(VIDEO_SUFFIXES[:4])}, ...)")
        video = VideoReader(p)
        return FrameSequence(p, [], video, video.frame_count, p.parent)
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
    return FrameSequence(p, files, None, len(files), p)
