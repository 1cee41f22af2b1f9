"""Image sequences on disk: which files are frames, in which order, and ``times.txt`` (torch-free).

Frame order is natural (numbers compared by value: ``f2`` < ``f10``); hidden files (``.name``)
are never frames. A KITTI odometry sequence keeps its left colour frames in ``SEQ/image_2/``, a
raw drive in ``DRIVE/image_02/data/``, a plain stereo folder in ``DIR/left/``; any other folder is its
own frame folder. ``times.txt``
(KITTI odometry) holds one timestamp in seconds per frame.
"""

from __future__ import annotations

import os
import re
from pathlib import Path

import numpy as np

from undemon.errors import BadInputError

__all__ = ["IMAGE_SUFFIXES", "VIDEO_SUFFIXES", "natural_key", "is_image_file", "is_video_file",
           "list_folder_images", "frame_folder", "read_times"]

IMAGE_SUFFIXES = (".png", ".jpg", ".jpeg", ".bmp", ".tif", ".tiff", ".webp", ".ppm", ".pgm", ".pnm")
VIDEO_SUFFIXES = (".mp4", ".avi", ".mov", ".mkv", ".webm", ".m4v", ".mpg", ".mpeg", ".wmv", ".flv")


def natural_key(path: str | os.PathLike[str]) -> list[object]:
    """Sort key of a file name with numbers compared by value: frame2 < frame10."""
    return [int(t) if t.isdigit() else t.lower() for t in re.split(r"(\d+)", Path(path).name)]


def is_image_file(path: Path) -> bool:
    """Whether ``path`` has an image suffix."""
    return Path(path).suffix.lower() in IMAGE_SUFFIXES


def is_video_file(path: Path) -> bool:
    """Whether ``path`` has a video suffix."""
    return Path(path).suffix.lower() in VIDEO_SUFFIXES


def list_folder_images(folder: Path) -> list[Path]:
    """Image files directly inside ``folder`` (not recursive, hidden files skipped), natural order."""
    files = [p for p in Path(folder).iterdir() if p.is_file() and is_image_file(p) and not p.name.startswith(".")]
    return sorted(files, key=natural_key)


def frame_folder(sequence: Path) -> Path:
    """The folder holding a sequence's frames: ``SEQ/image_2`` (KITTI odometry), ``DRIVE/image_02/data``
    (KITTI raw), ``DIR/left`` (a plain stereo folder) when present, else ``sequence`` itself."""
    p = Path(sequence)
    return next((f for f in (p / "image_2", p / "image_02" / "data", p / "left") if f.is_dir()), p)


def read_times(path: Path) -> np.ndarray:
    """KITTI ``times.txt``: one timestamp (seconds) per line -> float64 [N]; blank lines skipped.

    Raises BadInputError naming the file (and line) when it cannot be read or a value is not a number.
    """
    values = []
    try:
        lines = Path(path).read_text(encoding="utf-8").splitlines()
    except (OSError, UnicodeDecodeError) as exc:
        raise BadInputError(f"{path}: cannot read timestamps ({exc})") from None
    for lineno, line in enumerate(lines, start=1):
        if not line.strip():
            continue
        try:
            values.append(float(line.split()[0]))
        except ValueError:
            raise BadInputError(f"{path}: line {lineno}: not a timestamp: {line.strip()[:30]!r}") from None
    arr = np.asarray(values, np.float64)
    if not np.isfinite(arr).all():
        raise BadInputError(f"{path}: non-finite timestamp")
    return arr
