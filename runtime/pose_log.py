"""Incremental trajectory files that survive interruption and say when they are incomplete.

``PoseLog`` appends one line per pose to ``poses_kitti.txt.partial`` and ``poses_tum.txt.partial``
(created with their folder at the first pose) and flushes after every pose, so a run that is
killed keeps every pose it had computed in those readable files (complete lines;
``undemon.formats.read_kitti_poses`` reads them). ``close()`` (a run that finished) renames
them to ``poses_kitti.txt`` / ``poses_tum.txt``. Leaving the ``with`` block by an exception
(bad input, Ctrl-C, SIGTERM) keeps the ``.partial`` names: the poses so far are there, and the
name says they are not the whole sequence. A run that stopped before its first pose leaves
no file; the first pose of a new run replaces old ``.partial`` files.
"""

from __future__ import annotations

import os
from pathlib import Path
from types import TracebackType
from typing import TextIO

import numpy as np

from undemon.errors import OutputError
from undemon.formats.poses import format_kitti_pose_line, format_tum_line

__all__ = ["PARTIAL_SUFFIX", "PoseLog"]

PARTIAL_SUFFIX = ".partial"


class PoseLog:
    """Writes ``kitti_path`` and ``tum_path`` incrementally (see the module docstring).

    Args:
        kitti_path, tum_path: the final file names.
        fsync_every: also ``os.fsync`` every this many poses (0 = only at close).
    """

    def __init__(self, kitti_path: str | os.PathLike[str], tum_path: str | os.PathLike[str],
                 fsync_every: int = 100) -> None:
        self.paths = (Path(kitti_path), Path(tum_path))
        self.partials = tuple(p.with_name(p.name + PARTIAL_SUFFIX) for p in self.paths)
        self.fsync_every = int(fsync_every)
        self.count = 0
        self._handles: list[TextIO] = []
        self._closed = False

    def _open(self) -> None:
        try:
            for p in self.partials:
                p.parent.mkdir(parents=True, exist_ok=True)
                self._handles.append(open(p, "w", encoding="utf-8"))
        except OSError as exc:
            self._release()
            raise OutputError(f"{exc.filename}: cannot write the trajectory: {exc.strerror}") from None

    def append(self, pose: np.ndarray, timestamp: float) -> None:
        """Write one camera-to-world pose [4, 4] with its timestamp (seconds)."""
        if not self._handles:
            self._open()
        kitti, tum = self._handles
        kitti.write(format_kitti_pose_line(pose) + "\n")
        tum.write(format_tum_line(timestamp, pose) + "\n")
        self.count += 1
        for h in self._handles:
            h.flush()
            if self.fsync_every and self.count % self.fsync_every == 0:
                os.fsync(h.fileno())

    def _release(self) -> None:
        """Flush, fsync and close the ``.partial`` files (kept under those names)."""
        for h in self._handles:
            h.flush()
            os.fsync(h.fileno())
            h.close()

    def close(self) -> None:
        """The run is complete: rename the ``.partial`` files to their final names."""
        if self._closed:
            return
        self._closed = True
        self._release()
        if self._handles:
            for partial, final in zip(self.partials, self.paths):
                os.replace(partial, final)

    def abandon(self) -> None:
        """The run stopped early: keep the poses so far under the ``.partial`` names."""
        if self._closed:
            return
        self._closed = True
        self._release()

    def __enter__(self) -> "PoseLog":
        return self

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        if exc_type is None:
            self.close()
        else:
            self.abandon()
