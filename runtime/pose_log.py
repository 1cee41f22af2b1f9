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

import contextlib
import os
from pathlib import Path
from types import TracebackType
from typing import TextIO

import numpy as np

from undemon.atomic import write_failure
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
            self._release(strict=False)
            raise write_failure(exc.filename or self.partials[0], exc) or OutputError(
                f"{exc.filename}: cannot write the trajectory: {exc.strerror}") from None

    def append(self, pose: np.ndarray, timestamp: float | str) -> None:
        """Write one camera-to-world pose [4, 4] with its timestamp (seconds, or an exact stamp's
        text: ``undemon.formats.poses.stamp_text``)."""
        if not self._handles:
            self._open()
        kitti, tum = self._handles
        try:
            kitti.write(format_kitti_pose_line(pose) + "\n")
            tum.write(format_tum_line(timestamp, pose) + "\n")
            for h in self._handles:
                h.flush()
                if self.fsync_every and (self.count + 1) % self.fsync_every == 0:
                    os.fsync(h.fileno())
        except OSError as exc:
            raise write_failure(self.partials[0], exc) or OutputError(
                f"{self.partials[0]}: cannot write the trajectory: {exc.strerror or exc}") from None
        self.count += 1

    def _release(self, strict: bool = True) -> None:
        """Flush, fsync and close the ``.partial`` files (kept under those names). A failure raises
        OutputError after every file is closed; ``strict=False`` (the run already failed) raises
        nothing and keeps what reached the files."""
        failed: tuple[Path, OSError] | None = None
        for h, partial in zip(self._handles, self.partials):
            try:
                h.flush()
                os.fsync(h.fileno())
            except OSError as exc:
                failed = failed or (partial, exc)
            with contextlib.suppress(OSError):
                h.close()
        if failed is not None and strict:
            partial, exc = failed
            raise write_failure(partial, exc) or OutputError(
                f"{partial}: cannot write the trajectory: {exc.strerror or exc}") from None

    def close(self) -> None:
        """The run is complete: rename the ``.partial`` files to their final names (kept as
        ``.partial`` when the last lines cannot be written)."""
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
        self._release(strict=False)

    def __enter__(self) -> PoseLog:
        return self

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        if exc_type is None:
            self.close()
        else:
            self.abandon()
