"""``undemon-infer odometry`` as a library call: a sequence -> trajectory files, plot, depth, map.

The run is the job runner's (``undemon.runtime.job.run_job``): the sequence's frames (a frame
folder, a KITTI layout, a plain rig's ``left/``, a video: ``undemon.runtime.sources``; a ROS 2 bag:
``undemon.runtime.bag``), its motion
(``undemon.runtime.estimators.MotionFrames``: the pose network's steps, or geometry on the depth
network's depth), and the sinks of ``undemon.runtime.pose_sinks``. Outputs in ``out_dir``:
``poses_kitti.txt`` (one line per frame, frame 0 = identity), ``poses_tum.txt`` (timestamps: a
bag's header stamps, ``times.txt`` when present, else the video's frame rate, else frame index /
10 Hz),
``trajectory.png``; with ``write_depth`` the depth files of every frame in ``out_dir/depth/``; with
``map_path`` one voxel-downsampled coloured point cloud of the drive. The log's "steps:" line says
how many steps each method gave. The pose files are written incrementally
(``undemon.runtime.pose_log``): a run that stops early keeps its poses as ``.partial`` files.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from undemon.camera import Camera
from undemon.runtime.depth import DepthEstimator
from undemon.runtime.depth_job import DECODE_WORKERS  # one count for both jobs
from undemon.runtime.estimators import MotionFrames
from undemon.runtime.intrinsics import CameraFlags
from undemon.runtime.job import JobSummary, run_job
from undemon.runtime.odometry import PoseSource, check_sequence_length
from undemon.runtime.pose_sinks import DEFAULT_RATE_HZ, DepthOf, MapOptions, MapSink, PoseFiles, Trajectory
from undemon.runtime.sinks import InvalidPixels, Sink, depth_sinks
from undemon.runtime.sources import CameraRule, FrameSequence, FrameSource
from undemon.runtime.writers import DEFAULT_SAVE

__all__ = ["OdometrySummary", "MapOptions", "timestamps_from", "run_odometry", "run_odometry_job",
           "pose_only_threads", "KITTI_NAME", "TUM_NAME", "PLOT_NAME"]

KITTI_NAME = "poses_kitti.txt"
TUM_NAME = "poses_tum.txt"
PLOT_NAME = "trajectory.png"


def pose_only_threads(cores: int | None = None) -> int:
    """Inference threads for an odometry run of the pose network alone on ``cores`` cores (default:
    this machine's): the cores the ``DECODE_WORKERS`` leave, at least 1. On 2 cores one inference
    thread is faster than two (``benchmarks/runtime-2026-12-15/pipeline_threads_odometry.txt``):
    decoding is most of the CPU, and a second inference thread mostly waits for a core."""
    from undemon.runtime.session import default_threads

    return max(1, (default_threads() if cores is None else int(cores)) - DECODE_WORKERS)


@dataclass
class OdometrySummary:
    """Totals of an odometry run."""

    frames: int = 0
    seconds: float = 0.0
    path_length_m: float = 0.0
    invalid_pixels: int = 0
    camera: Camera | None = None
    map_voxels: int = 0
    map_dropped: int = 0
    timestamps_from: str = ""

    @property
    def fps(self) -> float:
        """Frames per second over the whole run."""
        return self.frames / self.seconds if self.seconds > 0 else 0.0


def timestamps_from(seq: FrameSequence) -> str:
    """Where the TUM timestamps of ``seq`` come from: a bag's header stamps, ``times.txt`` beside
    the frames (checked: one per frame), the video's frame rate, or the frame index at
    ``DEFAULT_RATE_HZ``."""
    from undemon.runtime.bag import RosBag

    base = seq.base
    if isinstance(base, RosBag):
        return f"the bag's header stamps ({base.topic})"
    if seq.video is None and getattr(base, "timestamps", lambda: None)() is not None:
        return str(seq.root / "times.txt")
    if seq.video is not None and seq.video.fps > 0:
        return f"the video's frame rate ({seq.video.fps:g} Hz)"
    return f"frame index / {DEFAULT_RATE_HZ:g} Hz"


def run_odometry(source: FrameSource, motion: MotionFrames, sinks: Sequence[Sink], *,
                 flags: CameraFlags | None = None, log: Callable[[str], None] = lambda _m: None,
                 wrap: Callable[[Iterable, int], Iterable] | None = None) -> JobSummary:
    """Run ``motion`` over the frames of ``source`` (a sequence whose length the caller checked:
    ``check_sequence_length``) into ``sinks`` (``undemon.runtime.pose_sinks``).

    ``flags``: camera intrinsics from the command line, for the depth network; without it (the
    pose network alone takes no intrinsics) a calibration file beside the frames is still checked
    against them, and no camera line is logged. The log's last line says which method gave how
    many steps.
    """
    with_depth = motion.depth is not None
    rule = CameraRule(flags if with_depth else None, motion.depth.metadata.camera if with_depth else NO_CAMERA)
    summary = run_job(source, motion, sinks, rule, workers=DECODE_WORKERS, log=log, wrap=wrap,
                      camera_lines=with_depth)
    log(motion.summary())
    return summary


#: the training camera of a run without the depth network: fitted to the frames where no
#: calibration file is found, and used by nothing (the pose network takes no intrinsics)
NO_CAMERA = Camera(1.0, 1.0, 0.5, 0.5, 1, 1, source="none (the pose network takes no intrinsics)")


def run_odometry_job(seq: FrameSequence, out_dir: Path, pose_source: PoseSource, *,
                     depth: DepthEstimator | None = None, write_depth: bool = False,
                     map_options: MapOptions | None = None, flags: CameraFlags | None = None,
                     gt_positions: np.ndarray | None = None, log: Callable[[str], None] = lambda _m: None,
                     wrap: Callable[[Iterable, int], Iterable] | None = None,
                     save: Sequence[str] = DEFAULT_SAVE, both_directions: bool = False,
                     method: str = "network", sinks: Sequence[Sink] = ()) -> OdometrySummary:
    """Run the odometry over ``seq`` and write the outputs (see the module docstring).

    Args:
        pose_source: the pose network (``PoseNetSource``) or any ``PoseSource``.
        depth: the depth estimator, needed for ``write_depth``, ``map_options`` and the geometric methods.
        flags: camera intrinsics from the command line (see ``undemon.runtime.intrinsics``).
        gt_positions: [M, 3] ground-truth camera centres overlaid on the plot.
        wrap: ``wrap(iterable, total)`` may wrap the frame iterator (a progress bar).
        both_directions: average each step's two estimates (``Odometry``; the network's steps only).
        method: "network", "geometric" or "auto" (the last two need ``depth``).
        sinks: more sinks of the motion (an MCAP file, a live view), after the files'; one whose
            ``needs_depth`` is true gets each frame's depth.
    """
    with_depth = write_depth or map_options is not None or any(getattr(s, "needs_depth", False) for s in sinks)
    motion = MotionFrames(pose_source, method, depth, depth_results=with_depth, both_directions=both_directions,
                          sequence_name=seq.source)
    invalid = InvalidPixels(lambda _m: None, lambda _f: "")
    trajectory = Trajectory(out_dir / PLOT_NAME, gt_positions, title=seq.source.name)
    every: list[Sink] = [PoseFiles(out_dir / KITTI_NAME, out_dir / TUM_NAME, log), trajectory]
    if with_depth:
        every.append(DepthOf([*(depth_sinks(out_dir / "depth", save) if write_depth else []), invalid]))
    map_sink = MapSink(map_options) if map_options is not None else None
    if map_sink is not None:
        every.append(map_sink)
    check_sequence_length(seq, int(pose_source.snippet))
    summary = OdometrySummary(timestamps_from=timestamps_from(seq))
    job = run_odometry(seq.frame_source, motion, [*every, *sinks], flags=flags, log=log, wrap=wrap)
    summary.frames, summary.seconds, summary.camera = job.images, job.seconds, motion.camera
    summary.path_length_m, summary.invalid_pixels = trajectory.path_length_m, invalid.pixels
    if map_sink is not None:
        summary.map_voxels, summary.map_dropped = len(map_sink.voxels), map_sink.voxels.dropped
    return summary
