"""``undemon-infer odometry`` as a library call: a sequence -> trajectory files, plot, depth, map.

Outputs in ``out_dir``: ``poses_kitti.txt`` (one line per frame, frame 0 = identity),
``poses_tum.txt`` (timestamps from ``times.txt`` when present, else the video's frame rate, else
frame index / 10 Hz), ``trajectory.png``; with ``write_depth`` the depth files of every frame in
``out_dir/depth/``; with ``map_path`` one voxel-downsampled coloured point cloud of the drive.
``method`` (``undemon.odometry_methods``): "network" chains the pose network's steps, "geometric"
and "auto" run the depth network on every frame and measure each step with geometry
(``undemon.runtime.geometric``); the log's "steps:" line says how many steps each gave.
The pose files are written incrementally (``undemon.runtime.pose_log``). Frames are decoded and
preprocessed ahead on background threads and depth files written on a writer thread
(``undemon.runtime.pipeline``); the networks run on the main thread.
"""

from __future__ import annotations

import contextlib
import tempfile
import time
from collections.abc import Callable, Iterable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from undemon.camera import Camera
from undemon.errors import BadInputError
from undemon.eval.plots import draw_trajectory
from undemon.eval.pose_metrics import path_length
from undemon.eval.pose_windows import WindowRecorder
from undemon.formats.poses import read_kitti_poses
from undemon.formats.sequence import read_times
from undemon.odometry_methods import FALLBACK
from undemon.runtime.depth import DepthEstimator
from undemon.runtime.depth_job import DECODE_WORKERS  # one count for both jobs
from undemon.runtime.geometric import GeometricOdometry
from undemon.runtime.image import read_image, to_rgb8
from undemon.runtime.inputs import FrameSequence
from undemon.runtime.intrinsics import CameraFlags, camera_log_lines, check_calibration, resolve_camera
from undemon.runtime.motion import PoseNetSource
from undemon.runtime.odometry import Odometry, PoseSource, check_frame_size, check_sequence_length
from undemon.runtime.pipeline import IO_OPENCV_THREADS, BackgroundWriter, Prefetch, opencv_threads, sigterm_as_interrupt
from undemon.runtime.pointcloud import VoxelMap, depth_to_points, write_ply
from undemon.runtime.pose_log import PoseLog
from undemon.runtime.writers import DEFAULT_SAVE, write_depth_outputs, write_png
from undemon.wording import counted

__all__ = ["OdometrySummary", "MapOptions", "sequence_timestamps", "run_odometry_job", "pose_only_threads",
           "trajectory_and_windows", "KITTI_NAME", "TUM_NAME", "PLOT_NAME"]

KITTI_NAME = "poses_kitti.txt"
TUM_NAME = "poses_tum.txt"
PLOT_NAME = "trajectory.png"
DEFAULT_RATE_HZ = 10.0


def pose_only_threads(cores: int | None = None) -> int:
    """Inference threads for an odometry run of the pose network alone on ``cores`` cores (default:
    this machine's): the cores the ``DECODE_WORKERS`` leave, at least 1. On 2 cores one inference
    thread is faster than two (``benchmarks/runtime-2026-12-15/pipeline_threads_odometry.txt``):
    decoding is most of the CPU, and a second inference thread mostly waits for a core."""
    from undemon.runtime.session import default_threads

    return max(1, (default_threads() if cores is None else int(cores)) - DECODE_WORKERS)


@dataclass(frozen=True)
class MapOptions:
    """Point-cloud map settings: voxel edge (m), voxel cap, pixel stride, farthest depth kept (m)."""

    path: Path
    voxel_m: float = 0.2
    max_voxels: int = 1_000_000
    stride: int = 4
    max_depth_m: float = 50.0


@dataclass
class OdometrySummary:
    """Totals of an odometry run."""

    frames: int = 0
    seconds: float = 0.0
    pose_seconds: float = 0.0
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


def sequence_timestamps(seq: FrameSequence) -> tuple[Callable[[int], float], str]:
    """(index -> seconds, description): ``times.txt`` beside the frames, the video's rate, or 10 Hz."""
    times = seq.root / "times.txt"
    if seq.video is None and times.is_file():
        values = read_times(times)
        if len(values) < seq.length:
            raise BadInputError(f"{times}: {counted(len(values), 'timestamp')} for {counted(seq.length, 'frame')}")
        return (lambda i: float(values[i])), str(times)
    if seq.video is not None and seq.video.fps > 0:
        rate = seq.video.fps
        return (lambda i: i / rate), f"the video's frame rate ({rate:g} Hz)"
    return (lambda i: i / DEFAULT_RATE_HZ), f"frame index / {DEFAULT_RATE_HZ:g} Hz"


def _same_network_input(depth: DepthEstimator, pose_source: PoseSource) -> bool:
    """Whether the pose network's per-frame input is the depth network's (same size and channel
    order, both ``to_network_input``), so that one resize serves both."""
    if not isinstance(pose_source, PoseNetSource):
        return False
    d, p = depth.metadata, pose_source.model.metadata
    return (d.input_height, d.input_width) == (p.input_height, p.input_width) and pose_source.order == "rgb"


@contextlib.contextmanager
def _note_if_stopped(log_file: PoseLog, log: Callable[[str], None]) -> Iterator[None]:
    """Log where the poses of a run that stopped early are (PoseLog keeps them as ``.partial``)."""
    try:
        yield
    except BaseException:
        if log_file.count:
            kitti, tum = log_file.partials
            log(f"stopped early: the poses of the first {counted(log_file.count, 'frame')} are in {kitti} and "
                f"{tum.name} "
                "(.partial: not the whole sequence)")
        raise


def _check_camera(where: Path, first: np.ndarray, depth: DepthEstimator | None, flags: CameraFlags | None) -> None:
    """Refuse the intrinsics of a run whose calibration file (or, with depth, flags) do not fit its
    first frame ``first``: the camera depth would use, or without depth the calibration file alone
    (the pose network takes no intrinsics, but a broken file is not ignored)."""
    h, w = first.shape[:2]
    if depth is not None:
        resolve_camera(where, w, h, flags, depth.metadata.camera)
    else:
        check_calibration(where, w, h)


def _odometer(pose_source: PoseSource, method: str, both_directions: bool) -> Odometry | GeometricOdometry:
    """The job's odometry of ``method``; geometric: each step measured on a worker thread beside the
    next frame's depth network (each pose one frame later)."""
    if method == "network":
        return Odometry(pose_source, both_directions)
    return GeometricOdometry(pose_source, fallback=FALLBACK[method], pipelined=True)


def run_odometry_job(seq: FrameSequence, out_dir: Path, pose_source: PoseSource, *,
                     depth: DepthEstimator | None = None, write_depth: bool = False,
                     map_options: MapOptions | None = None, flags: CameraFlags | None = None,
                     gt_positions: np.ndarray | None = None, log: Callable[[str], None] = lambda _m: None,
                     wrap: Callable[[Iterable, int], Iterable] | None = None,
                     save: Sequence[str] = DEFAULT_SAVE, both_directions: bool = False,
                     method: str = "network") -> OdometrySummary:
    """Run the odometry over ``seq`` and write the outputs (see the module docstring).

    Args:
        pose_source: the pose network (``PoseNetSource``) or any ``PoseSource``.
        depth: the depth estimator, needed for ``write_depth`` and ``map_options``.
        flags: camera intrinsics from the command line (see ``undemon.runtime.intrinsics``).
        gt_positions: [M, 3] ground-truth camera centres overlaid on the plot.
        wrap: ``wrap(iterable, total)`` may wrap the frame iterator (a progress bar).
        both_directions: average each step's two estimates (``Odometry``; the network's steps only).
        method: "network", "geometric" or "auto" (the last two need ``depth``).
    """
    geometric = method != "network"
    if (write_depth or map_options is not None or geometric) and depth is None:
        raise ValueError("write_depth, map_options and geometric odometry need a depth estimator")
    check_sequence_length(seq, int(pose_source.snippet))
    stamp, summary_stamps = sequence_timestamps(seq)
    summary = OdometrySummary(timestamps_from=summary_stamps)
    depth_dir = out_dir / "depth"
    voxels = VoxelMap(map_options.voxel_m, map_options.max_voxels) if map_options else None
    pending: dict[int, tuple[np.ndarray, np.ndarray]] = {}  # frame -> camera-frame points awaiting a pose
    trajectory: list[np.ndarray] = []  # camera-to-world poses as written
    odo = _odometer(pose_source, method, both_directions)
    # the pose network's inputs, unless it never runs (geometric: the previous step where geometry fails)
    prepare_here = isinstance(pose_source, PoseNetSource) and FALLBACK.get(method) != "previous"
    shares_input = depth is not None and prepare_here and _same_network_input(depth, pose_source)
    size: tuple[int, int] | None = None
    start = time.perf_counter()

    def load(key: tuple[int, Path | np.ndarray]) -> tuple[int, np.ndarray, np.ndarray | None, Any]:
        """(index, frame, depth network input, pose network input): a folder's frames are decoded and
        resized here, on DECODE_WORKERS threads, beside the networks on the main thread."""
        index, frame = key
        image = read_image(frame) if isinstance(frame, Path) else frame
        x_depth = depth.network_input(image) if depth is not None else None
        if x_depth is not None and shares_input:  # the same resize and scaling: computed once
            return index, image, x_depth, pose_source.prepared_from(x_depth)
        # PoseNetSource.prepare is a pure function of the frame; any other source's prepare runs in
        # frame order on the main thread (Odometry.push), as the PoseSource protocol promises
        return index, image, x_depth, pose_source.prepare(image) if prepare_here else None

    def emit(poses: list[np.ndarray], log_file: PoseLog) -> None:
        for pose in poses:
            index = log_file.count
            log_file.append(pose, stamp(index))
            trajectory.append(np.asarray(pose, dtype=np.float64).copy())
            if voxels is not None and index in pending:
                xyz, rgb = pending.pop(index)
                voxels.add(xyz @ pose[:3, :3].T + pose[:3, 3], rgb)

    if seq.files:  # intrinsics that do not fit fail before any output file exists (a video: at its first frame)
        _check_camera(seq.files[0], read_image(seq.files[0]), depth, flags)
    keys = enumerate(seq.files) if seq.files else enumerate(seq)  # a video decodes in order, on one thread
    workers = DECODE_WORKERS if seq.files else 1
    log_file = PoseLog(out_dir / KITTI_NAME, out_dir / TUM_NAME)
    with sigterm_as_interrupt(), opencv_threads(IO_OPENCV_THREADS), log_file, _note_if_stopped(log_file, log), \
            Prefetch(keys, load, workers=workers, label=lambda k: seq.frame_name(k[0])) as prefetch, \
            BackgroundWriter() as writer:
        frames: Iterable = prefetch if wrap is None else wrap(prefetch, seq.length)
        for index, frame, x_depth, x_pose in frames:
            h, w = frame.shape[:2]
            if size is None:
                size = (w, h)
                if depth is None and not seq.files:
                    _check_camera(seq.source, frame, None, flags)
                if depth is not None:
                    where = seq.files[0] if seq.files else seq.source
                    summary.camera = resolve_camera(where, w, h, flags, depth.metadata.camera)
                    for line in camera_log_lines(summary.camera):
                        log(line)
            else:
                check_frame_size(size, frame, seq.frame_name(index))  # before its depth outputs
            disparity = depth.run_network(x_depth) if depth is not None else None
            if disparity is not None and (write_depth or map_options is not None):
                result = depth.result(disparity, w, h, summary.camera)
                summary.invalid_pixels += result.n_invalid
                if write_depth:
                    name = seq.frame_name(index)
                    writer.submit(write_depth_outputs, depth_dir, name, result, None, save,
                                  label=f"depth outputs of {name}")
                if map_options is not None:
                    pending[index] = depth_to_points(result.depth_m, result.camera, to_rgb8(frame),
                                                     stride=map_options.stride, max_depth_m=map_options.max_depth_m)
            t0 = time.perf_counter()
            name = seq.frame_name(index)
            poses = (odo.push(frame, disparity, summary.camera, depth.metadata.baseline_m, x_pose, name)
                     if geometric else odo.push(frame, x_pose, name))
            summary.pose_seconds += time.perf_counter() - t0
            emit(poses, log_file)
            summary.frames += 1
        if summary.frames == 0:
            raise BadInputError(f"{seq.source}: no frames")
        emit(odo.finish(seq.source), log_file)
    log(odo.summary() if geometric else f"steps: pose network {summary.frames - 1}")
    summary.seconds = time.perf_counter() - start
    written = np.stack(trajectory)
    summary.path_length_m = path_length(written)
    title = f"{seq.source.name}: {counted(summary.frames, 'frame')} (x-z, m)"
    write_png(out_dir / PLOT_NAME, draw_trajectory(written[:, :3, 3], gt_positions, title=title))
    if voxels is not None and map_options is not None:
        xyz, rgb = voxels.points()
        write_ply(map_options.path, xyz, rgb)
        summary.map_voxels, summary.map_dropped = len(voxels), voxels.dropped
    return summary


def trajectory_and_windows(seq: FrameSequence, pose_source: PoseSource,
                           wrap: Callable[[Iterable, int], Iterable] | None = None,
                           both_directions: bool = False, method: str = "network",
                           depth: DepthEstimator | None = None, flags: CameraFlags | None = None,
                           log: Callable[[str], None] = lambda _m: None) -> tuple[np.ndarray, np.ndarray | None]:
    """(camera-to-world poses [N, 4, 4] as ``run_odometry_job`` writes them, the pose network's own
    prediction per window [N-n+1, n, 4, 4] relative to each window's first frame) of ``seq``; the
    job's files go to a temporary folder (``undemon-eval pose --seq-dir``). The windows are None for
    a geometric ``method`` (the pose network runs only where the geometry fails)."""
    recorder = WindowRecorder(pose_source) if method == "network" else pose_source
    with tempfile.TemporaryDirectory(prefix="undemon-odometry-") as tmp:
        run_odometry_job(seq, Path(tmp), recorder, wrap=wrap, both_directions=both_directions, method=method,
                         depth=depth, flags=flags, log=log)
        poses = np.asarray(read_kitti_poses(Path(tmp) / KITTI_NAME), dtype=np.float64)
        return poses, recorder.windows() if isinstance(recorder, WindowRecorder) else None
