"""Split lists: which (drive folder, frame, side) a train / val / test set uses.

Two line formats are read:

- monodepth2: ``DATE/DATE_drive_NNNN_sync 69 l`` (folder, frame, side ``l`` = image_02, ``r`` = image_03;
  odometry lists use the sequence as folder: ``09 0 l``);
- undemon / image path: ``DATE/DATE_drive_NNNN_sync/image_02/data/0000000069.png`` (raw) or
  ``SEQ/image_2/000069.png`` (odometry).

``write_split`` writes the monodepth2 format. Split lists shipped with the package live in
``undemon/splits/`` (see its SOURCES.md); ``packaged_split`` gives their paths.
"""

from __future__ import annotations

import importlib.resources
import os
import re
from collections.abc import Iterable
from pathlib import Path
from typing import NamedTuple

from undemon.atomic import atomic_write_text
from undemon.errors import BadInputError
from undemon.formats._text import read_text

__all__ = ["SplitEntry", "read_split", "write_split", "packaged_split", "PACKAGED_SPLITS"]

PACKAGED_SPLITS = ("test_files_eigen.txt", "test_scenes_eigen.txt", "test_files_stereo.txt",
                   "test_scenes_stereo.txt", "eigen_zhou/train_files.txt", "eigen_zhou/val_files.txt")

_RAW_PATH = re.compile(r"^(?P<folder>.+)/image_0(?P<cam>[23])/data/(?P<frame>\d+)\.(png|jpg)$")
_ODOM_PATH = re.compile(r"^(?P<folder>.+)/image_(?P<cam>[23])/(?P<frame>\d+)\.(png|jpg)$")


class SplitEntry(NamedTuple):
    """One image of a split: drive / sequence ``folder``, ``frame`` index, ``side`` "l" or "r"."""

    folder: str
    frame: int
    side: str

    @property
    def raw_image_path(self) -> str:
        """Relative KITTI raw image path, e.g. ``DATE/drive_sync/image_02/data/0000000069.png``."""
        return f"{self.folder}/image_0{2 if self.side == 'l' else 3}/data/{self.frame:010d}.png"


def _parse_line(line: str, path: str | os.PathLike[str], lineno: int) -> SplitEntry:
    tokens = line.split()
    if len(tokens) == 1:
        for pattern in (_RAW_PATH, _ODOM_PATH):
            m = pattern.match(tokens[0])
            if m:
                return SplitEntry(m["folder"], int(m["frame"]), "l" if m["cam"] == "2" else "r")
        raise BadInputError(f"{path}: line {lineno}: not an image path of the form "
                            f"DRIVE/image_02/data/NNNNNNNNNN.png: {line[:60]!r}")
    if len(tokens) in (2, 3):
        side = tokens[2] if len(tokens) == 3 else "l"
        if side not in ("l", "r"):
            raise BadInputError(f"{path}: line {lineno}: side must be 'l' or 'r', got {side[:10]!r}")
        if not tokens[1].isdigit():
            raise BadInputError(f"{path}: line {lineno}: frame is not a non-negative integer: {tokens[1][:20]!r}")
        return SplitEntry(tokens[0], int(tokens[1]), side)
    raise BadInputError(f"{path}: line {lineno}: expected 'FOLDER FRAME SIDE' or an image path, "
                        f"got {len(tokens)} fields")


def read_split(path: str | os.PathLike[str]) -> list[SplitEntry]:
    """A split file (monodepth2 or image-path format, mixed is fine) -> entries in file order."""
    entries = [_parse_line(line.strip(), path, n)
               for n, line in enumerate(read_text(path, "split").splitlines(), start=1) if line.strip()]
    if not entries:
        raise BadInputError(f"{path}: split file has no entries")
    return entries


def write_split(path: str | os.PathLike[str], entries: Iterable[SplitEntry | tuple[str, int, str]]) -> None:
    """Write entries as a monodepth2 split file (``folder frame side`` a line), atomically."""
    lines = []
    for e in entries:
        folder, frame, side = e
        if side not in ("l", "r") or not str(folder) or " " in str(folder) or int(frame) < 0:
            raise BadInputError(f"{path}: bad split entry {tuple(e)!r}")
        lines.append(f"{folder} {int(frame)} {side}\n")
    atomic_write_text(path, "".join(lines))


def packaged_split(name: str) -> Path:
    """Path of a split list shipped in ``undemon/splits/`` (``.txt`` optional), e.g. ``eigen_zhou/train_files``."""
    rel = name if name.endswith(".txt") else name + ".txt"
    resource = importlib.resources.files("undemon.splits").joinpath(*rel.split("/"))
    if rel not in PACKAGED_SPLITS or not resource.is_file():
        raise BadInputError(f"unknown packaged split {name!r}; available: {', '.join(PACKAGED_SPLITS)}")
    return Path(str(resource))
