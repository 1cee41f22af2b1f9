"""Sinks of a sequence's motion (``undemon.runtime.estimators.MotionResult`` per frame).

``PoseFiles``: ``poses_kitti.txt`` and ``poses_tum.txt``, written as the poses come
(``undemon.runtime.pose_log``: ``.partial`` until the run completes); ``Trajectory``: the poses in
memory, the path length and the top-view plot; ``MapSink``: every frame's depth fused into one
coloured point cloud at its pose; ``DepthOf``: depth sinks (``undemon.runtime.sinks``) fed each
frame's depth (``undemon-infer odometry --depth``).

They follow the ``Sink`` protocol of ``undemon.runtime.sinks``: ``write(frame, result)`` per frame
in order, ``end(tail)`` once when the run completed (``tail``: the poses only the sequence's end
gives), ``close()`` always. A pose may come frames after its frame; each sink keeps what it needs
of a frame until then.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from undemon.formats.poses import stamp_text
from undemon.plots import draw_trajectory
from undemon.runtime.bag import BagFrame
from undemon.runtime.estimators import IndexedPose, MotionResult
from undemon.runtime.image import to_rgb8
from undemon.runtime.pointcloud import VoxelMap, depth_to_points, write_ply
from undemon.runtime.pose_log import PoseLog
from undemon.runtime.sinks import Sink
from undemon.runtime.sources import Frame
from undemon.runtime.writers import write_png
from undemon.trajectory import path_length
from undemon.wording import counted

__all__ = ["DEFAULT_RATE_HZ", "PoseFiles", "Trajectory", "MapOptions", "MapSink", "FrameNames", "DepthOf"]

#: the frame rate assumed for frames without timestamps (no ``times.txt``, a video without a rate)
DEFAULT_RATE_HZ = 10.0


def _poses(result: MotionResult | None) -> list[IndexedPose]:
    return [] if result is None else result.poses


class PoseFiles:
    """The KITTI and TUM pose files; a frame's TUM timestamp is a bag's exact header stamp, its own
    (``Frame.timestamp``) or its index / ``DEFAULT_RATE_HZ``. A run that stops early keeps its poses
    as ``.partial`` files and ``log`` says where they are."""

    def __init__(self, kitti_path: Path, tum_path: Path, log: Callable[[str], None] = lambda _m: None) -> None:
        self.pose_log = PoseLog(kitti_path, tum_path)
        self.log = log
        self._stamps: dict[int, float | str] = {}
        self._ended = False

    def write(self, frame: Frame, result: MotionResult) -> None:
        """Keep the frame's timestamp; append the poses that became known."""
        self._stamps[frame.index] = (stamp_text(frame.stamp_ns) if isinstance(frame, BagFrame)
                                     else frame.timestamp if frame.timestamp is not None
                                     else frame.index / DEFAULT_RATE_HZ)
        self._append(result.poses)

    def end(self, tail: MotionResult | None) -> None:
        """The last poses; the files take their final names."""
        self._append(_poses(tail))
        self.pose_log.close()
        self._ended = True

    def close(self) -> None:
        """After an error or an interrupt: the poses so far stay as ``.partial`` files."""
        if self._ended:
            return
        self.pose_log.abandon()
        if self.pose_log.count:
            kitti, tum = self.pose_log.partials
            self.log(f"stopped early: the poses of the first {counted(self.pose_log.count, 'frame')} are in {kitti} "
                     f"and {tum.name} (.partial: not the whole sequence)")

    def _append(self, poses: list[IndexedPose]) -> None:
        for p in poses:
            self.pose_log.append(p.pose, self._stamps.pop(p.index))


class Trajectory:
    """The camera-to-world poses in memory (``poses``: [N, 4, 4] float64, metres) and, with
    ``plot_path``, the top-view plot (x-z) written at the end with ``gt_positions`` [M, 3]."""

    def __init__(self, plot_path: Path | None = None, gt_positions: np.ndarray | None = None,
                 title: str = "trajectory") -> None:
        self.plot_path, self.gt_positions, self.title = plot_path, gt_positions, title
        self._poses: list[np.ndarray] = []

    @property
    def poses(self) -> np.ndarray:
        """[N, 4, 4] camera-to-world poses so far."""
        return np.stack(self._poses) if self._poses else np.empty((0, 4, 4))

    @property
    def path_length_m(self) -> float:
        """Length of the camera path in metres."""
        return path_length(self.poses) if self._poses else 0.0

    def write(self, frame: Frame, result: MotionResult) -> None:
        """Keep the poses that became known."""
        self._poses += [p.pose for p in result.poses]

    def end(self, tail: MotionResult | None) -> None:
        """The last poses; the plot."""
        self._poses += [p.pose for p in _poses(tail)]
        if self.plot_path is not None:
            title = f"{self.title}: {counted(len(self._poses), 'frame')} (x-z, m)"
            write_png(self.plot_path, draw_trajectory(self.poses[:, :3, 3], self.gt_positions, title=title))

    def close(self) -> None:
        """Nothing to release."""


@dataclass(frozen=True)
class MapOptions:
    """Point-cloud map settings: voxel edge (m), voxel cap, pixel stride, farthest depth kept (m)."""

    path: Path
    voxel_m: float = 0.2
    max_voxels: int = 1_000_000
    stride: int = 4
    max_depth_m: float = 50.0


class MapSink:
    """Every frame's depth (camera-frame points, every ``stride``-th pixel) moved to the world by its
    pose and fused into voxels (``VoxelMap``); one binary PLY at the end."""

    def __init__(self, options: MapOptions) -> None:
        self.options = options
        self.voxels = VoxelMap(options.voxel_m, options.max_voxels)
        self._pending: dict[int, tuple[np.ndarray, np.ndarray]] = {}  # frame -> points awaiting its pose

    def write(self, frame: Frame, result: MotionResult) -> None:
        """Keep the frame's points until its pose is known; fuse those whose pose came."""
        if result.depth is not None and frame.image is not None:
            o = self.options
            self._pending[frame.index] = depth_to_points(result.depth.depth_m, result.depth.camera,
                                                         to_rgb8(frame.image), stride=o.stride,
                                                         max_depth_m=o.max_depth_m)
        self._fuse(result.poses)

    def end(self, tail: MotionResult | None) -> None:
        """Fuse the last frames; write the PLY."""
        self._fuse(_poses(tail))
        xyz, rgb = self.voxels.points()
        write_ply(self.options.path, xyz, rgb)

    def close(self) -> None:
        """Nothing to release (no map is written for a run that did not complete)."""

    def _fuse(self, poses: list[IndexedPose]) -> None:
        for p in poses:
            if p.index in self._pending:
                xyz, rgb = self._pending.pop(p.index)
                self.voxels.add(xyz @ p.pose[:3, :3].T + p.pose[:3, 3], rgb)


class FrameNames:
    """The name of every frame, in order (``names``: a file's stem, an array's index)."""

    def __init__(self) -> None:
        self.names: list[str] = []

    def write(self, frame: Frame, result: MotionResult) -> None:
        """Keep the frame's name."""
        self.names.append(frame.name if not frame.video_frame else f"{frame.index:06d}")

    def end(self, tail: MotionResult | None) -> None:
        """Nothing more."""

    def close(self) -> None:
        """Nothing to release."""


class DepthOf:
    """``sinks`` (depth sinks of ``undemon.runtime.sinks``) fed each frame's depth; a video's frames
    named by their number (``000000``, as a frame folder's by their stems)."""

    def __init__(self, sinks: Sequence[Sink]) -> None:
        self.sinks = list(sinks)

    def write(self, frame: Frame, result: MotionResult) -> None:
        """The frame's depth to every sink."""
        if result.depth is None:
            return
        named = replace(frame, name=f"{frame.index:06d}") if frame.video_frame else frame
        for sink in self.sinks:
            sink.write(named, result.depth)

    def end(self, tail: MotionResult | None) -> None:
        """The sinks' end."""
        for sink in self.sinks:
            sink.end(None)

    def close(self) -> None:
        """Close the sinks."""
        for sink in self.sinks:
            sink.close()
