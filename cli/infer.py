"""`undemon-infer`: metric depth maps and trajectories from images with the ONNX runtime (no torch)."""

from __future__ import annotations

import contextlib
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import click
import numpy as np

from undemon.backend_names import CHOICES as BACKEND_CHOICES
from undemon.cli.common import (
    Group,
    both_directions_option,
    centre_option,
    mirror_option,
    model_option,
    note_if_not_centred,
    progress_wrapper,
    run_cli,
    threads_option,
    version_option,
)
from undemon.cli.common import log as _log
from undemon.cli.infer_cluster import (
    check_local_flags,
    depth_cluster_options,
    depth_on_cluster,
    odometry_on_cluster,
    ray_option,
)
from undemon.errors import BadInputError
from undemon.odometry_methods import CHOICES as METHOD_CHOICES
from undemon.odometry_methods import DEFAULT as DEFAULT_METHOD
from undemon.precision import CHOICES as PRECISION_CHOICES
from undemon.wording import counted

__all__ = ["main", "DEFAULT_OUT"]

CONTEXT = {"help_option_names": ["-h", "--help"], "max_content_width": 100}
DEFAULT_OUT = Path("undemon_out")

GROUP_EXAMPLES = """
\b
Examples:
  undemon-infer depth frame.png                       # -> undemon_out/frame_depth.npy, frame_disp.jpg
  undemon-infer depth photos/ --out depth/ --model export/
  undemon-infer odometry kitti/sequences/09 --gt kitti/poses/09.txt --out run09/
\b
Models: --model DIR is a folder written by undemon-export (disp.onnx, pose.onnx); without it
the bundled default model is used.

Backends: --backend auto|onnxruntime|openvino and --precision auto|fp32|bf16|int8 (both
commands). auto picks, per network, the fastest this CPU and installation allow: OpenVINO
(when installed) with the int8 file (disp_int8.onnx) where the model has one, else bf16 where
the CPU has AMX-BF16 / AVX512-BF16, else fp32; onnxruntime alone: int8, else fp32 (it has no
bf16). The first line printed says which backend and precision each network runs.
"""

DEPTH_EXAMPLES = """
\b
Examples:
  undemon-infer depth frame.png
  undemon-infer depth photos/ "more/*.jpg" --out depth/ --model export/
  undemon-infer depth drive.mp4 --out frames/          # frames as drive_000000_depth.npy, ...
  undemon-infer depth img.png --fx 721.5 --cy 172.8 --ply
  undemon-infer depth frames/ --save depth16          # only the KITTI 16-bit PNGs
  undemon-infer depth frames/ --out depth/ --ray      # on a Ray cluster (or a local one)
  undemon-infer depth img.png --backend onnxruntime --precision fp32
  undemon-infer depth img.png --mirror-average        # also the mirrored image: twice the time
  undemon-infer depth rec/ --topic /cam/image_raw --mcap out/depth.mcap --save none
\b
Outputs per image (STEM = the file name without extension), in --out [undemon_out/], chosen
with --save (comma-separated) [npy,color]:
  npy      STEM_depth.npy   float32 depth in metres, NaN where invalid
  depth16  STEM_depth.png   uint16 depth in metres x 256 (KITTI), 0 where invalid
  color    STEM_disp.jpg    colour (magma) disparity for viewing (JPEG)
  ply      STEM.ply         coloured point cloud in camera coordinates (also --ply)
and a record of the input behind them, .undemon-sources/STEM.json (its path and SHA-256), with
which undemon-eval depth --pred refuses predictions of another image of the same name.
--save none writes none of them (with --mcap).
\b
ROS 2 bags (pip install ".[ros]"): an input that is a rosbag2 folder (with metadata.yaml) or a
.db3 / .mcap file is read as a bag: the images of --topic (sensor_msgs/msg/Image in rgb8, bgr8,
mono8 or mono16 - the full 16-bit range mapped to 8 bits - or CompressedImage in jpeg or png),
frames named BAGSTEM_000000, ..., stamped with their header stamps, and the camera of the first
sensor_msgs/msg/CameraInfo beside them (/cam/image_raw -> /cam/camera_info, or
--camera-info-topic; P for an image_rect topic, else K; flags --fx/... win over it).
--mcap PATH writes one ROS 2 MCAP file for the run (any input): per frame a
sensor_msgs/msg/Image on /undemon/depth/image (32FC1, metres, NaN where invalid) and its
sensor_msgs/msg/CameraInfo on /undemon/depth/camera_info, with the frame's stamp and frame_id
(a bag's; "camera" and the frame's position at 10 Hz for images), in rosbag2's MCAP layout
(Foxglove, ros2 bag play); it appears only when the run completes. A bag is checked before any
work (readable, --topic one of its image topics); a message that cannot be decoded or whose
stamp goes back stops the run as a bad image does.
\b
Camera intrinsics, in order of preference: --fx/--fy/--cx/--cy (pixels of the input image;
fy defaults to fx, cx/cy to the image centre), then a KITTI calibration file where the KITTI
layouts put it (SEQ/calib.txt for SEQ/image_2/*.png, DATE/calib_cam_to_cam.txt for
DATE/DRIVE/image_02/data/*.png, and each frame's own file in stereo 2015 and the object benchmark:
training/calib_cam_to_cam/000000.txt for training/image_2/000000_10.png, training/calib/000008.txt
for training/image_2/000008.png; nowhere else), then the model's training camera scaled to the
image (another aspect ratio: fx scaled by the width, square pixels: fy = fx). The run
prints which one it used ("camera: ..."). Depth = fx * baseline / disparity_px, baseline =
the training rig's.
Inputs are never overwritten: a run whose outputs would replace an input is refused.
\b
On a Ray cluster (pip install ".[cluster]"): --ray ADDRESS (ray start's HOST:PORT) or
--ray alone (RAY_ADDRESS, the cluster ray start left here, else a local one). A pool of
actors (--ray-actors N [CPUs // --threads], --threads [1] each, the model loaded once per
actor) writes the same files as a local run; inputs, --out and --model must be at the same
path on every node. OUT/manifest.parquet lists every input: its outputs, status
(done, failed, skipped), error, milliseconds, backend, precision. A bad input is a failed
row (exit code 2 at the end, 0 with --skip-bad), a dead worker's inputs are redone, and
--resume skips the inputs whose outputs an earlier run completed.
\b
Bad input: a missing, empty, truncated or corrupt image (or one over 50 megapixels) stops the run
with "error: FILE: problem" and exit code 2; the outputs of the images before it are complete.
With --skip-bad it is skipped, reported ("skipped: FILE: problem") and counted in the summary;
exit code 0 unless every input was skipped. Invalid pixels (non-finite or non-positive
disparity) are NaN in .npy, 0 in .png and black in _disp.jpg, and counted in the summary.
An unwritable --out is reported before any work (exit 3); Ctrl-C / SIGTERM stop cleanly (exit
130 / 143): every file written is complete, none is partial.
"""

ODOMETRY_EXAMPLES = """
\b
Examples:
  undemon-infer odometry kitti/sequences/09 --out run09/
  undemon-infer odometry kitti/sequences/09 --gt kitti/poses/09.txt --map run09/map.ply --voxel 0.2
  undemon-infer odometry frames/ --depth --out run/    # any folder of frames, natural order
  undemon-infer odometry drive.mp4 --out run/
  undemon-infer odometry kitti/sequences/0* --out runs/ --ray   # runs/00/, runs/01/, ...
  undemon-infer odometry kitti/sequences/09 --mirror-average --both-directions   # averaged
  undemon-infer odometry kitti/sequences/09 --method network     # the pose network's steps only
  undemon-infer odometry drive.mcap --topic /cam/image_rect --mcap run/run.mcap --depth
  undemon-infer odometry frames/ --foxglove 127.0.0.1:8765 --foxglove-wait 60   # live in Foxglove
\b
Methods (--method): geometric measures each step from corners tracked between the frames, the
depth network's metric depth of the first frame and PnP (the depth network runs on every
frame); where a step cannot be measured (too few corners or inliers: textureless or blurred
frames) it repeats the previous step. auto does the same with the pose network's step there
instead. network chains the pose network's steps. The log's "steps:" line says how many steps
each method gave.
\b
Outputs in --out [undemon_out/]:
  poses_kitti.txt  12 numbers a line (row-major 3x4 camera-to-world [R|t], metres), one line per
                   frame, frame 0 = identity
  poses_tum.txt    timestamp tx ty tz qx qy qz qw (a bag's header stamps, times.txt beside the
                   frames, else the video's frame rate, else frame index / 10 Hz)
  trajectory.png   top view (x right, z forward, metres), ground truth overlaid with --gt
  depth/           per-frame depth files (with --depth; which ones: --save [npy,color]; none:
                   --save none, with --mcap)
\b
ROS 2 bags (pip install ".[ros]"): a rosbag2 folder or a .db3 / .mcap file is read as the
images of --topic, as undemon-infer depth reads it (see its --help), stamped with the header
stamps; --frame-step N keeps every N-th frame (of any sequence). --mcap PATH writes one ROS 2
MCAP file (any input) with, per frame and the input's stamp and frame_id: /tf
(tf2_msgs/msg/TFMessage, odom -> the camera frame), /undemon/odom (nav_msgs/msg/Odometry) and
/undemon/path (nav_msgs/msg/Path, the trajectory so far, at most 1000 poses: thinned evenly);
with --depth the depth (/undemon/depth/image, 32FC1 metres) and its camera
(/undemon/depth/camera_info); with --points STRIDE /undemon/points (sensor_msgs/msg/PointCloud2
in the camera frame, x y z float32, rgb packed). odom is the first frame's camera frame (x
right, y down, z forward). It appears only when the run completes.
\b
Live view (pip install ".[live]"): --foxglove HOST:PORT serves Foxglove's WebSocket protocol
while the run goes: each frame's image (/undemon/image), depth and camera, with --points a
point cloud, and as its pose comes /tf, /undemon/pose and the path so far (/undemon/path). In
Foxglove: Open connection, Foxglove WebSocket. It listens on loopback only unless
--foxglove-public is given (the protocol has no authentication); --foxglove-wait SECONDS waits
for a viewer before the first frame.
\b
On a Ray cluster (pip install ".[cluster]"): several sequences with --ray run in parallel, one
task each, each writing what a local run of it writes into OUT/<its name>. OUT/manifest.parquet
lists every sequence (its files, status, error, milliseconds, frames) and is rewritten as each
one ends; --resume skips the sequences it lists as done whose files are all still there.
\b
The pose files are written as the run goes (poses_kitti.txt.partial, poses_tum.txt.partial,
flushed every frame) and get their final names when the run completes. A run that stops early
(bad input: exit 2; Ctrl-C / SIGTERM: exit 130 / 143; a hard kill) keeps every pose computed so
far in the .partial files, and says so ("stopped early: ...").
\b
Bad input stops the run with "error: FILE: problem" and exit code 2, keeping the poses so far:
an unreadable or truncated frame, a frame whose size differs from the first frame's (mixed
sizes are refused, not resized: they mean another camera or crop, and the poses would not
chain), a times.txt with too few or unparseable lines, or a pose model that returns non-finite
values. Refused before any output is written: fewer frames than the pose model's window, and a
calibration file that is unparseable or does not fit the frames (with or without --depth).
"""


def _camera_flags(fx: float | None, fy: float | None, cx: float | None, cy: float | None):  # noqa: ANN202
    from undemon.runtime.intrinsics import CameraFlags

    return CameraFlags(fx, fy, cx, cy)  # checked here, where the values enter


def camera_options(func: Callable[..., Any]) -> Callable[..., Any]:
    """--fx/--fy/--cx/--cy."""
    for name, text in (("cy", "Principal point y in pixels [image centre]."),
                       ("cx", "Principal point x in pixels [image centre]."),
                       ("fy", "Focal length y in pixels [= fx]."),
                       ("fx", "Focal length x in pixels of the input image (wins over a KITTI calibration "
                              "file).")):
        func = click.option(f"--{name}", name, type=float, default=None, help=text)(func)
    return func


def backend_options(func: Callable[..., Any]) -> Callable[..., Any]:
    """--backend/--precision."""
    func = click.option("--precision", type=click.Choice(PRECISION_CHOICES), default="auto",
                        show_default=True,
                        help="Arithmetic: auto = the fastest this CPU allows (int8 when the model has an int8 "
                             "file, else bf16 on OpenVINO with AMX/AVX512-BF16, else fp32).")(func)
    return click.option("--backend", type=click.Choice(BACKEND_CHOICES), default="auto",
                        show_default=True, help="Inference backend: auto = OpenVINO when installed, else "
                                                "onnxruntime.")(func)


def save_option(default: str = "npy,color") -> Callable[[Callable[..., Any]], Callable[..., Any]]:
    """--save KINDS."""
    return click.option("--save", "save", default=default, show_default=True, metavar="KINDS",
                        help="Outputs per image, comma-separated: npy (float32 metres), depth16 (KITTI 16-bit PNG), "
                             "color (JPEG view of the disparity), ply (point cloud).")


@click.group(cls=Group, epilog=GROUP_EXAMPLES, context_settings=CONTEXT)
@version_option
def main() -> None:
    """Metric depth and ego-motion from monocular images (UnDEMoN, ONNX runtime, no torch)."""


@main.command(epilog=DEPTH_EXAMPLES, context_settings=CONTEXT)
@click.argument("paths", nargs=-1, required=True)
@click.option("--out", "out", type=click.Path(path_type=Path), default=DEFAULT_OUT, show_default=True,
              help="Output folder (created).")
@model_option("(or its disp.onnx)")
@camera_options
@save_option()
@click.option("--ply", is_flag=True, default=False, help="Also write a coloured point cloud STEM.ply per image "
                                                          "(= adding ply to --save).")
@click.option("--skip-bad", is_flag=True, default=False,
              help="Skip unreadable images / videos (each reported as 'skipped: FILE: problem', counted in the "
                   "summary) instead of stopping at the first one with exit code 2.")
@threads_option()
@mirror_option("depth")
@backend_options
@click.option("--topic", default=None, metavar="TOPIC",
              help="The image topic of the ROS 2 bags among PATHS (sensor_msgs/msg/Image or CompressedImage).")
@click.option("--camera-info-topic", default=None, metavar="TOPIC",
              help="The bags' sensor_msgs/msg/CameraInfo topic [the one beside --topic, when there is one].")
@click.option("--mcap", "mcap", type=click.Path(path_type=Path), default=None, metavar="PATH",
              help="Also write the run's depth and cameras into one ROS 2 MCAP file PATH (.mcap).")
@depth_cluster_options
@run_cli
def depth(paths: tuple[str, ...], out: Path, model: Path | None, fx: float | None, fy: float | None,
          cx: float | None, cy: float | None, save: str, ply: bool, skip_bad: bool, threads: int | None,
          mirror_average: bool, backend: str, precision: str, topic: str | None, camera_info_topic: str | None,
          mcap: Path | None, ray: str | None, ray_actors: int | None, resume: bool) -> None:
    """Metric depth maps for images, folders of images, glob patterns, videos or ROS 2 bags (PATHS...)."""
    if ray is not None:
        depth_on_cluster(paths, out, ray, click.get_current_context().params)
        return
    check_local_flags(ray_actors=ray_actors, resume=resume)
    from undemon.runtime.bag import is_bag, with_bags
    from undemon.runtime.bundle import ModelBundle
    from undemon.runtime.depth import DepthEstimator
    from undemon.runtime.depth_job import plan_outputs, run_depth_job
    from undemon.runtime.writers import check_output_dir, parse_save

    kinds = ("ply",) * ply if save.strip().lower() == "none" else parse_save(save, ply)
    if not kinds and mcap is None:
        raise BadInputError("--save none writes nothing: give --mcap PATH too")
    if mcap is not None and mcap.suffix.lower() != ".mcap":
        raise BadInputError(f"--mcap {mcap}: the file name must end in .mcap")
    if (topic is not None or camera_info_topic is not None) and not any(is_bag(p) for p in paths):
        raise BadInputError("--topic / --camera-info-topic: no input is a ROS 2 bag (a folder with metadata.yaml, "
                            "a .db3 or .mcap file)")
    inputs = with_bags(paths, topic, camera_info_topic)
    flags = _camera_flags(fx, fy, cx, cy)
    plan_outputs(inputs.items(), out, kinds, mcap)
    if kinds:
        check_output_dir(out)
    if mcap is not None:
        check_output_dir(mcap.parent)
    bundle = ModelBundle.load(model, need=("disp",), threads=threads, backend=backend, precision=precision)
    _log(bundle.describe())
    estimator = DepthEstimator(bundle, mirror_average=mirror_average)
    summary = run_depth_job(inputs, out, estimator, flags=flags, save=kinds, skip_bad=skip_bad, log=_log,
                            wrap=progress_wrapper("depth"), mcap=mcap)
    invalid = (f"; {counted(summary.invalid_pixels, 'invalid pixel')} in "
               f"{counted(summary.images_with_invalid, 'image')}" if summary.invalid_pixels else "; no invalid pixels")
    skipped = f"; {len(summary.skipped)} skipped (bad input)" if summary.skipped else ""
    where = ", ".join(([f"outputs in {out}"] if kinds else []) + ([f"MCAP {mcap}"] if mcap is not None else []))
    click.echo(f"depth: {counted(summary.images, 'image')}, mean {summary.mean_ms:.1f} ms per image (network "
               f"{summary.mean_model_ms:.1f} ms){invalid}{skipped}; {where}")


@main.command(epilog=ODOMETRY_EXAMPLES, context_settings=CONTEXT)
@click.argument("seq_dirs", nargs=-1, required=True, type=click.Path(path_type=Path), metavar="SEQ_DIR...")
@click.option("--out", "out", type=click.Path(path_type=Path), default=DEFAULT_OUT, show_default=True,
              help="Output folder (created).")
@model_option()
@click.option("--gt", "gt", type=click.Path(path_type=Path), default=None,
              help="Ground-truth KITTI poses file: overlaid on trajectory.png, and its path length, the step "
                   "correlation and the ATE printed beside the estimate's.")
@click.option("--depth", "write_depth", is_flag=True, default=False,
              help="Also write depth files per frame into OUT/depth/.")
@click.option("--map", "map_path", type=click.Path(path_type=Path), default=None,
              help="Fuse every frame's depth and pose into one coloured point cloud (.ply).")
@click.option("--voxel", type=click.FloatRange(min=0, min_open=True), default=0.2, show_default=True,
              help="Voxel edge of the --map point cloud in metres.")
@click.option("--max-voxels", type=click.IntRange(min=1), default=1_000_000, show_default=True,
              help="Cap on the --map voxels (bounded memory; later points beyond it are dropped).")
@click.option("--map-max-depth", type=click.FloatRange(min=0, min_open=True), default=50.0, show_default=True,
              help="Farthest depth (m) fused into the --map.")
@save_option()
@camera_options
@threads_option("all cores; a frame folder without --depth or --map: the cores left beside the 2 decoding "
                "threads, at least 1")
@mirror_option("odometry")
@both_directions_option
@centre_option
@click.option("--method", type=click.Choice(METHOD_CHOICES), default=DEFAULT_METHOD, show_default=True,
              help="How each step is measured: geometric (tracked corners, the depth network's depth, PnP), "
                   "auto (geometric, the pose network where geometry fails) or network (the pose network).")
@backend_options
@click.option("--mcap", "mcap", type=click.Path(path_type=Path), default=None, metavar="PATH",
              help="Also write the poses, the path so far and the transforms (with --depth the depth and its "
                   "camera; with --points a point cloud) of every frame into one ROS 2 MCAP file PATH (.mcap).")
@click.option("--points", "points", type=click.IntRange(min=1), default=None, metavar="STRIDE",
              help="Also a point cloud per frame in the --mcap (sensor_msgs/msg/PointCloud2) and the live view: "
                   "the depth of every STRIDE-th row and column, in the camera frame, coloured.")
@click.option("--foxglove", "foxglove", default=None, metavar="HOST:PORT",
              help="Stream each frame's image, depth, pose and the path so far to Foxglove over its WebSocket "
                   "protocol on HOST:PORT (or a port: 127.0.0.1) while the run goes.")
@click.option("--foxglove-public", is_flag=True, default=False,
              help="Let --foxglove listen on an address other than loopback (the stream has no authentication).")
@click.option("--foxglove-wait", type=click.FloatRange(min=0), default=0.0, show_default=True, metavar="SECONDS",
              help="Before the first frame, wait up to SECONDS for a viewer to connect to --foxglove.")
@click.option("--topic", default=None, metavar="TOPIC",
              help="The image topic of a ROS 2 bag SEQ_DIR (sensor_msgs/msg/Image or CompressedImage).")
@click.option("--camera-info-topic", default=None, metavar="TOPIC",
              help="The bag's sensor_msgs/msg/CameraInfo topic [the one beside --topic, when there is one].")
@click.option("--frame-step", type=click.IntRange(min=1), default=1, show_default=True,
              help="Keep every N-th frame (a high frame rate: a 30 Hz bag with 3 moves as KITTI's 10 Hz).")
@ray_option
@click.option("--resume", is_flag=True, default=False,
              help="With --ray: skip the sequences that OUT/manifest.parquet lists as done by an earlier run, "
                   "with every file it lists still there.")
@run_cli
def odometry(seq_dirs: tuple[Path, ...], ray: str | None, out: Path, model: Path | None, gt: Path | None,
             write_depth: bool, map_path: Path | None, voxel: float, max_voxels: int, map_max_depth: float, save: str,
             fx: float | None, fy: float | None, cx: float | None, cy: float | None, threads: int | None,
             mirror_average: bool, both_directions: bool, centre_principal_point: bool, method: str, backend: str,
             precision: str, topic: str | None, camera_info_topic: str | None, frame_step: int,
             mcap: Path | None, points: int | None, foxglove: str | None, foxglove_public: bool,
             foxglove_wait: float, resume: bool) -> None:
    """6-DoF metric trajectory of an image sequence (KITTI sequence folder, frame folder, video or ROS 2 bag)."""
    if ray is not None or len(seq_dirs) > 1:  # each into OUT/<its name>, one task each
        odometry_on_cluster(seq_dirs, out, ray, click.get_current_context().params)
        return
    check_local_flags(resume=resume)
    seq_dir = seq_dirs[0]
    from undemon.formats.poses import read_kitti_poses
    from undemon.runtime.bundle import ModelBundle
    from undemon.runtime.depth import DepthEstimator
    from undemon.runtime.motion import PoseNetSource
    from undemon.runtime.odometry_job import KITTI_NAME, TUM_NAME, MapOptions, pose_only_threads, run_odometry_job
    from undemon.runtime.writers import check_output_dir

    kinds = _odometry_save(save, mcap)
    live = _live_address(foxglove, foxglove_public)
    seq = _open_sequence(seq_dir, topic, camera_info_topic, frame_step)
    sinks = _motion_sinks(seq, mcap, write_depth, points, live is not None)
    flags = _camera_flags(fx, fy, cx, cy)
    gt_poses = read_kitti_poses(gt) if gt is not None else None
    if gt_poses is not None:
        seq.check_frame_count(len(gt_poses), gt)
    gt_positions = gt_poses[:, :3, 3] if gt_poses is not None else None
    outputs = {(out / KITTI_NAME).resolve(), (out / TUM_NAME).resolve()}
    if gt is not None and gt.resolve() in outputs:
        raise BadInputError(f"{gt}: the ground truth would be overwritten by the outputs; choose another --out")
    check_output_dir(out)
    if map_path is not None:
        check_output_dir(map_path.parent)  # Path("map.ply").parent is Path(".")
    depth_outputs = write_depth or map_path is not None or bool(points) or live is not None
    need_depth = depth_outputs or _method_note(method, both_directions)
    if flags.given and not need_depth:
        _log("note: --fx/--fy/--cx/--cy are used for depth only (--depth, --map); the pose network takes "
             "no intrinsics")
    if threads is None and not depth_outputs and seq.files:
        threads = pose_only_threads()  # also for the geometric methods' depth network: faster on 2 cores
    bundle = ModelBundle.load(model, need=("pose", "disp") if need_depth else ("pose",), threads=threads,
                              backend=backend, precision=precision)
    _log(bundle.describe())
    estimator = DepthEstimator(bundle, mirror_average=mirror_average) if need_depth else None
    map_options = MapOptions(map_path, voxel, max_voxels, max_depth_m=map_max_depth) if map_path else None
    source = PoseNetSource(bundle, mirror_average=mirror_average, centre_principal_point=centre_principal_point)
    note_if_not_centred(centre_principal_point, source)
    with _live_view(live, points, foxglove_wait) as views:
        summary = run_odometry_job(seq, out, source, depth=estimator, write_depth=write_depth,
                                   map_options=map_options, flags=flags, gt_positions=gt_positions, log=_log,
                                   wrap=progress_wrapper("odometry"), save=kinds, both_directions=both_directions,
                                   method=method, sinks=[*sinks, *views])
    _log(f"timestamps: {summary.timestamps_from}")
    extra = _odometry_extra(summary, write_depth, map_path, mcap)
    if gt_poses is not None:
        extra += "; " + _against_ground_truth(read_kitti_poses(out / KITTI_NAME), gt_poses, out / KITTI_NAME, gt)
    click.echo(f"odometry: {counted(summary.frames, 'frame')}, {summary.fps:.1f} frames/s, path length "
               f"{summary.path_length_m:.2f} m{extra}; poses in {out / KITTI_NAME}")


def _odometry_save(save: str, mcap: Path | None) -> tuple[str, ...]:
    """The depth files' kinds of odometry's --save (none: with --mcap only)."""
    from undemon.runtime.writers import parse_save

    kinds = () if save.strip().lower() == "none" else parse_save(save)
    if "ply" in kinds:
        raise BadInputError("--save ply is for undemon-infer depth; odometry fuses point clouds with --map")
    if not kinds and mcap is None:
        raise BadInputError("--save none writes no depth files: give --mcap PATH for the depth (with --depth)")
    return kinds


def _odometry_extra(summary: Any, write_depth: bool, map_path: Path | None, mcap: Path | None) -> str:
    """The summary line's parts after the path length: the map, the invalid depth pixels, the MCAP."""
    extra = f"; map: {summary.map_voxels} voxels in {map_path}" if map_path else ""
    if write_depth or map_path is not None:
        extra += (f"; {counted(summary.invalid_pixels, 'invalid depth pixel')} (non-finite disparity)"
                  if summary.invalid_pixels
                  else "; no invalid depth pixels")
    if summary.map_dropped:
        extra += f" ({summary.map_dropped} points dropped: outside the grid or over --max-voxels)"
    return extra + (f"; MCAP {mcap}" if mcap is not None else "")


def _open_sequence(path: Path, topic: str | None, camera_info_topic: str | None, frame_step: int) -> Any:
    """The sequence at ``path`` (a ROS 2 bag read as its ``topic``), every ``frame_step``-th frame."""
    from undemon.runtime.bag import is_bag
    from undemon.runtime.inputs import open_sequence

    if (topic is not None or camera_info_topic is not None) and not is_bag(path):
        raise BadInputError(f"--topic / --camera-info-topic: {path} is not a ROS 2 bag (a folder with "
                            "metadata.yaml, a .db3 or .mcap file)")
    return open_sequence(path, topic, camera_info_topic).every(frame_step)


def _motion_sinks(seq: Any, mcap: Path | None, write_depth: bool, points: int | None, live: bool) -> list[Any]:
    """The sinks of --mcap (checked before any work: its name, not in the input, writable)."""
    from undemon.runtime.writers import check_output_dir

    if points is not None and mcap is None and not live:
        raise BadInputError("--points: give --mcap PATH or --foxglove HOST:PORT for the point clouds")
    if mcap is None:
        return []
    from undemon.runtime.mcap_motion_sink import McapMotionSink

    if mcap.suffix.lower() != ".mcap":
        raise BadInputError(f"--mcap {mcap}: the file name must end in .mcap")
    source = seq.source.resolve()
    if mcap.resolve() == source or source in mcap.resolve().parents:
        raise BadInputError(f"{mcap}: is (or lies inside) the input {seq.source}; choose another --mcap")
    check_output_dir(mcap.parent)
    return [McapMotionSink(mcap, depth=write_depth, points_stride=points or 0)]


def _live_address(foxglove: str | None, public: bool) -> tuple[str, int] | None:
    """(host, port) of --foxglove (loopback unless --foxglove-public), checked before any work; the
    SDK's install line when it is missing."""
    if foxglove is None:
        if public:
            raise BadInputError("--foxglove-public: give --foxglove HOST:PORT too")
        return None
    from undemon.runtime.live_view import listen_address, require_sdk

    address = listen_address(foxglove, public)
    require_sdk()
    return address


@contextlib.contextmanager
def _live_view(address: tuple[str, int] | None, points: int | None, wait_s: float) -> Iterator[list[Any]]:
    """[the live view on ``address``] (none: []), waiting up to ``wait_s`` for a viewer; stopped at the end."""
    if address is None:
        yield []
        return
    from undemon.runtime.live_view import LiveView

    view = LiveView(*address, points_stride=points or 0)
    try:
        _log(f"live view: {view.url} (Foxglove: Open connection, Foxglove WebSocket)")
        if wait_s > 0 and not view.wait_for_viewer(wait_s):
            _log(f"live view: no viewer after {wait_s:g} s; running without one")
        yield [view]
    finally:
        view.close()


def _method_note(method: str, both_directions: bool) -> bool:
    """Whether ``method`` is a geometric one (it needs the depth network); notes a flag it ignores."""
    if both_directions and method != "network":
        _log(f"note: --both-directions averages the pose network's steps: it has no effect with --method {method} "
             "(use --method network)")
    return method != "network"


def _against_ground_truth(pred: np.ndarray, gt: np.ndarray, pred_path: Path, gt_path: Path) -> str:
    """'ground truth L m (+x%), step correlation r, ATE ...' of the written trajectory against --gt
    (BadInputError when they list different frame counts, e.g. a video whose count was an estimate)."""
    from undemon.eval.pose_metrics import NEARLY_CONSTANT_SPEED, ground_truth_comparison

    c = ground_truth_comparison(gt, pred, str(gt_path), str(pred_path))
    rel = f" ({100 * (c['length_ratio'] - 1):+.0f}%)" if c["length_ratio"] == c["length_ratio"] else ""
    r, variation = c["step_corr"], c["gt_speed_variation"]
    steady = (f" (the ground truth's speed varies by only {100 * variation:.1f}%: little to follow)"
              if variation < NEARLY_CONSTANT_SPEED and r == r else "")
    return (f"ground truth {c['gt_length_m']:.2f} m over the same {counted(int(c['frames']), 'frame')}{rel}, "
            f"step correlation "
            f"{'n/a' if r != r else f'{r:.2f}'}{steady}, ATE (SE3-aligned) {c['ate_se3_rmse_m']:.2f} m")


if __name__ == "__main__":
    main()
