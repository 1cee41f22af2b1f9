"""Incremental trajectory files that survive interruption.

``PoseLog`` appends one line per pose to ``poses_kitti.txt.partial`` and ``poses_tum.txt.partial``
and flushes after every pose, so a run that is killed keeps every pose it had computed in
those readable files (complete lines; ``undemon.formats.read_kitti_poses`` reads them). ``close()``
renames them to ``poses_kitti.txt`` / ``poses_tum.txt``; leaving the ``with`` block by an exception
(Ctrl-C included) also renames them, so an interrupted run ends with the poses so far under the
final names and no ``.partial`` file. Only a hard kill (SIGKILL, power loss) leaves ``.partial``
files behind; a new run replaces them.
"""

from __future__ import annotations

import os
from pathlib import Path
from types import TracebackType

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
        try:
            self._handles = [open(p, "w", encoding="utf-8") for p in self.partials]
        except OSError as exc:
            raise OutputError(f"{exc.filename}: cannot write the trajectory: {exc.strerror}") from None
        self._closed = False

    def append(self, pose: np.ndarray, timestamp: float) -> None:
        """Write one camera-to-world pose [4, 4] with its timestamp (seconds)."""
        kitti, tum = self._handles
        kitti.write(format_kitti_pose_line(pose) + "\n")
        tum.write(format_tum_line(timestamp, pose) + "\n")
        self.count += 1
        for h in self._handles:
            h.flush()
            if self.fsync_every and self.count % self.fsync_every == 0:
                os.fsync(h.fileno())

    def close(self) -> None:
        """Flush, fsync and rename the ``.partial`` files to their final names."""
        if self._closed:
            return
        self._closed = True
        for h, partial, final in zip(self._handles, self.partials, self.paths):
            h.flush()
            os.fsync(h.fileno())
            h.close()
            os.replace(partial, final)

    def __enter__(self) -> "PoseLog":
        return self

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        self.close()
