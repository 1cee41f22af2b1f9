"""`undemon-eval`: the paper's depth (Eigen / KITTI split) and pose (ATE, RPE, devkit) benchmarks."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import click
import numpy as np

from undemon.cli.common import (
    Group,
    both_directions_option,
    centre_option,
    check_output_files,
    mirror_option,
    model_option,
    run_cli,
    version_option,
)
from undemon.errors import BadInputError
from undemon.odometry_methods import CHOICES as METHOD_CHOICES
from undemon.odometry_methods import DEFAULT as DEFAULT_METHOD
from undemon.wording import counted

if TYPE_CHECKING:
    from undemon.eval.pose_eval import PoseSequence

CONTEXT = {"help_option_names": ["-h", "--help"], "max_content_width": 100}

GROUP_EXAMPLES = """
\b
Examples:
  undemon-eval pose --gt poses/09.txt --pred pred_09.txt --json pose.json --plot traj.png
  undemon-eval pose --gt poses/09.txt --pred p09.txt --gt poses/10.txt --pred p10.txt
  undemon-eval depth --data /kitti/raw --split eigen --pred disps.npy --json depth.json
  undemon-eval depth --data /kitti/stereo2015 --split kitti --pred disps.npy
"""

POSE_EXAMPLES = """
\b
Examples:
  undemon-eval pose --gt poses/09.txt --pred pred_09.txt
  undemon-eval pose --gt poses/09.txt --pred pred_09.txt --snippet 5 --scale-align --json out.json
  undemon-eval pose --gt 09.txt --pred a.txt --gt 10.txt --pred b.txt --seq 09 --seq 10 --plot t.png
  undemon-eval pose --gt data/synth/poses/03.txt --seq-dir data/synth/sequences/03 --model models/m
\b
Both files are KITTI pose files: one line per frame, 12 numbers (row-major 3x4 [R|t] of the
camera in the first frame's coordinates, metres). --seq-dir runs undemon-infer odometry's job
(same frame listing: image_2/ or image_02/data/ when present, natural order, hidden files
skipped; same chaining) and evaluates its trajectory.
\b
Snippet ATE: "ATE snip" (ate_snippet_m, re_snippet_rad) is computed on the n-frame windows of
the chained trajectory (every start frame, each window relative to its first frame), so it
includes the chaining. With --seq-dir and --snippet equal to the pose model's snippet, "ATE win"
(ate_snippet_sfm_m, re_snippet_sfm_rad) is SfMLearner's form as well: each window scored with
the network's own prediction for that window. JSON keys (the mean over sequences at the top
level, each sequence under "sequences"): ate_snippet_m, re_snippet_rad, [ate_snippet_sfm_m,
re_snippet_sfm_rad,] ate_se3_rmse_m, ate_sim3_rmse_m, rpe_trans_rmse_m, rpe_rot_rmse_deg,
t_err_pct, r_err_deg_per_100m (NaN is written as null; the devkit errors need a path longer
than 100 m).
"""

DEPTH_EXAMPLES = """
\b
Examples:
  undemon-eval depth --data /kitti/raw --split eigen --pred disps.npy
  undemon-eval depth --data /kitti/raw --split eigen --pred disps.npy --max-depth 50
  undemon-eval depth --data /kitti/raw --split eigen --pred disps.npy --crop eigen
  undemon-eval depth --data data/synth --split data/synth/splits/test_files.txt --velodyne-offset 0 --model m/
  undemon-eval depth --data data/synth --split data/synth/splits/test_files.txt --gt-source png --pred d.npy
  undemon-eval depth --data /kitti/stereo2015 --split kitti --pred disps.npz --json kitti.json
  undemon-eval depth --data data/synth --split data/synth/splits/test_files.txt --pred out/ --velodyne-offset 0
  undemon-eval depth --data /kitti/object --split object --model m/   # image_2/, velodyne/, calib/
\b
Predictions (--pred), one map per split line in split order:
  DIR           the --out folder of undemon-infer depth run on the split's images:
                DIR/STEM_depth.npy per image (metres, NaN = invalid; STEM = image name);
                a prediction of another image than the split's (KITTI names every drive's
                frames alike) is refused, from the record undemon-infer depth keeps of each
                input (DIR/.undemon-sources/; older outputs without it: a note, matched by name)
  FILE.npy      [N, H, W] disparities as a fraction of image width (network output), or
                depths in metres if the name ends in _depth.npy or with --pred-kind depth
  FILE.npz      "disp" (fraction of width) or "depth" ([N, H, W] metres)
Disparities are resized to each ground-truth image and converted with that frame's camera
(calib_cam_to_cam.txt; stereo 2015: calib_cam_to_cam/NNNNNN.txt; object layout: calib/NNNNNN.txt):
depth = f_x * b / (d * W). Without --pred, the model (--model, or the bundled one) is run on
each split image; its disparity is converted the same way with the model's training baseline b.
D1-all (KITTI split) judges the model's own disparity: saved depths are converted back with the
frame's f_x and the model's baseline (--baseline, else that of --model or the bundled model).
The object layout (split lines training/image_2/NNNNNN.png, or --split object for every frame
with a scan) is scored as the Eigen split: velodyne/NNNNNN.bin projected with the frame's
calib/NNNNNN.txt (P2 R0_rect Tr_velo_to_cam), --crop, --max-depth, metric. A plain stereo
folder (--split plain: left/ and depth/ PNGs, calib.yaml, as undemon-synth --layout plain writes)
is scored the same way against its depth/ PNGs. A predicted pixel without depth (NaN, as
undemon-infer writes it) counts as --max-depth, never dropped (per_image: invalid_pred_px).
JSON keys: abs_rel, sq_rel, rmse, rmse_log, d1, d2, d3 (+ d1_all on the KITTI split),
num_images, per_image.
"""


@click.group(cls=Group, epilog=GROUP_EXAMPLES, context_settings=CONTEXT)
@version_option
def main() -> None:
    """Evaluate depth and ego-motion with the protocols of the UnDEMoN paper.

    Depth: Eigen split (velodyne ground truth, Garg / Eigen crop, 80 / 50 m caps) and the KITTI
    split (stereo 2015 disparities, adds D1-all); metric by default, --median-scaling for
    monocular methods. Pose: ATE over n-frame snippets, full-trajectory ATE after SE(3) / Sim(3)
    alignment, relative pose error and the KITTI devkit t_err / r_err over 100..800 m.
    """


# ----------------------------------------------------------------------------------------- pose


def _read_poses(path: Path) -> np.ndarray:
    from undemon.formats import read_kitti_poses

    if not Path(path).is_file():
        raise BadInputError(f"{path}: pose file not found")
    return np.asarray(read_kitti_poses(path), dtype=np.float64)


def _run_odometry(seq_dir: Path, model: Path | None, gt_path: Path, frames: int, mirror_average: bool = False,
                  both_directions: bool = False, centre_principal_point: bool = False,
                  method: str = "network") -> tuple[np.ndarray, np.ndarray | None]:
    """(poses, per-window predictions) of ``undemon-infer odometry``'s job over ``seq_dir``; a frame
    folder that does not hold the ``frames`` poses of ``gt_path`` is refused before the run. The
    windows are None for the geometric methods (their steps are not the pose network's)."""
    from undemon.cli.common import log, note_if_not_centred, progress_wrapper
    from undemon.eval.pose_windows import WindowRecorder
    from undemon.runtime.bundle import ModelBundle
    from undemon.runtime.depth import DepthEstimator
    from undemon.runtime.estimators import MotionFrames
    from undemon.runtime.inputs import open_sequence
    from undemon.runtime.motion import PoseNetSource
    from undemon.runtime.odometry import check_sequence_length
    from undemon.runtime.odometry_job import run_odometry
    from undemon.runtime.pose_sinks import Trajectory

    seq = open_sequence(seq_dir)
    seq.check_frame_count(frames, gt_path)
    geometric = method != "network"
    bundle = ModelBundle.load(model, need=("pose", "disp") if geometric else ("pose",))
    source = PoseNetSource(bundle, mirror_average=mirror_average, centre_principal_point=centre_principal_point)
    note_if_not_centred(centre_principal_point, source)
    depth = DepthEstimator(bundle, mirror_average=mirror_average) if geometric else None
    recorder = WindowRecorder(source) if not geometric else None
    motion = MotionFrames(recorder or source, method, depth, both_directions=both_directions, sequence_name=seq.source)
    trajectory = Trajectory()
    check_sequence_length(seq, int(source.snippet))
    run_odometry(seq.frame_source, motion, [trajectory], wrap=progress_wrapper("odometry"),
                 log=log if geometric else lambda _m: None)
    return trajectory.poses, recorder.windows() if recorder is not None else None


@main.command(epilog=POSE_EXAMPLES, context_settings=CONTEXT)
@click.option("--gt", "gts", multiple=True, required=True, type=click.Path(path_type=Path),
              help="Ground-truth KITTI pose file; repeat for several sequences.")
@click.option("--pred", "preds", multiple=True, type=click.Path(path_type=Path),
              help="Predicted KITTI pose file, one per --gt, same frames.")
@click.option("--seq", "names", multiple=True, help="Sequence name per --gt for the table [file stem].")
@click.option("--seq-dir", "seq_dir", type=click.Path(path_type=Path), default=None,
              help="Instead of --pred: run undemon-infer odometry's job over this sequence folder or video "
                   "(one --gt); adds the SfMLearner-form snippet ATE.")
@model_option("to run over --seq-dir")
@click.option("--snippet", type=click.IntRange(2, 20), default=3, show_default=True,
              help="Frames per window of the snippet ATE, cut from the chained trajectory (the paper: 3; "
                   "ablation 2 and 5).")
@click.option("--scale-align", is_flag=True, default=False,
              help="Fit a least-squares scale per snippet (SfMLearner); metric models need none.")
@click.option("--json", "json_path", type=click.Path(path_type=Path), default=None, help="Write the metrics here.")
@click.option("--plot", "plot_path", type=click.Path(path_type=Path), default=None,
              help="Write a top-view (x-z) figure of ground truth and prediction, one panel per sequence.")
@mirror_option("pose")
@both_directions_option
@centre_option
@click.option("--method", type=click.Choice(METHOD_CHOICES), default=None,
              help=f"How --seq-dir's steps are measured, as undemon-infer odometry --method [{DEFAULT_METHOD}].")
@run_cli
def pose(gts: tuple[Path, ...], preds: tuple[Path, ...], names: tuple[str, ...], seq_dir: Path | None,
         model: Path | None, snippet: int, scale_align: bool, json_path: Path | None,
         plot_path: Path | None, mirror_average: bool, both_directions: bool, centre_principal_point: bool,
         method: str | None) -> None:
    """Pose metrics of predicted trajectories against KITTI ground truth, per sequence and mean."""
    from undemon.eval.plots import save_trajectory_panels
    from undemon.eval.pose_eval import evaluate_poses
    from undemon.eval.report import write_json
    from undemon.eval.tables import format_pose_table
    from undemon.plots import check_plot_name

    if seq_dir is not None:
        if preds or len(gts) != 1:
            raise BadInputError("--seq-dir takes exactly one --gt and no --pred")
    elif len(preds) != len(gts):
        raise BadInputError(f"{len(gts)} --gt file(s) but {len(preds)} --pred file(s): give one --pred per --gt")
    elif mirror_average or both_directions or centre_principal_point or method is not None:
        raise BadInputError("--mirror-average, --both-directions, --centre-principal-point and --method change how "
                            "--seq-dir is run; they do not apply to --pred files")
    if names and len(names) != len(gts):
        raise BadInputError(f"{len(names)} --seq name(s) for {len(gts)} --gt file(s)")
    check_output_files(json_path, plot_path)
    if plot_path is not None:
        check_plot_name(plot_path)
    seq_names = list(names) if names else [Path(g).stem for g in gts]
    if len(set(seq_names)) != len(seq_names):
        seq_names = [f"{i}:{n}" for i, n in enumerate(seq_names)]
    run = _OdometryRun(seq_dir, model, mirror_average, both_directions, centre_principal_point,
                       method or DEFAULT_METHOD) if seq_dir is not None else None
    sequences = [_pose_sequence(name, gt, preds[i] if run is None else None, run, snippet)
                 for i, (name, gt) in enumerate(zip(seq_names, gts))]
    result = evaluate_poses(sequences, snippet, scale_align)
    for name, m in result.per_sequence.items():
        for note in m["notes"]:
            click.echo(f"note: {name}: {note}", err=True)
    sfm = result.has_sfm_windows
    click.echo(f"pose: {counted(len(sequences), 'sequence')}, {snippet}-frame snippets (ATE snip: windows of the "
               f"chained trajectory{'; ATE win: the network per window (SfMLearner)' if sfm else ''})"
               f"{', scale-aligned' if scale_align else ', no scale fit (metric)'}")
    click.echo(format_pose_table(result.per_sequence))
    if json_path is not None:
        write_json(json_path, result.report())
        click.echo(f"wrote {json_path}", err=True)
    if plot_path is not None:
        save_trajectory_panels(plot_path, [(s.name, s.gt, s.pred) for s in sequences])
        click.echo(f"wrote {plot_path}", err=True)


@dataclass(frozen=True)
class _OdometryRun:
    """How ``--seq-dir`` is run (``undemon-infer odometry``'s job)."""

    seq_dir: Path
    model: Path | None
    mirror_average: bool
    both_directions: bool
    centre_principal_point: bool
    method: str


def _pose_sequence(name: str, gt_path: Path, pred_path: Path | None, run: _OdometryRun | None,
                   snippet: int) -> PoseSequence:
    """The ground truth of ``gt_path`` and the prediction of ``pred_path`` or of the odometry ``run``."""
    from undemon.eval.pose_eval import PoseSequence

    G = _read_poses(gt_path)
    if run is None:
        assert pred_path is not None
        return PoseSequence(name, G, _read_poses(pred_path), str(gt_path), str(pred_path))
    P, windows = _run_odometry(run.seq_dir, run.model, gt_path, G.shape[0], run.mirror_average,
                               run.both_directions, run.centre_principal_point, run.method)
    if windows is not None and windows.shape[1] != snippet:
        click.echo(f"note: {name}: the pose model sees {windows.shape[1]}-frame windows, --snippet is "
                   f"{snippet}: no SfMLearner-form snippet ATE", err=True)
        windows = None
    return PoseSequence(name, G, P, str(gt_path), str(run.seq_dir), windows)


# ---------------------------------------------------------------------------------------- depth


def _model_disparity_baseline(model: Path | None) -> float:
    """The training baseline (metres) of ``model`` (None: the bundled one), to turn saved depths back
    into the model's disparities."""
    from undemon.runtime.bundle import ModelBundle

    return float(ModelBundle.load(model, need=("disp",), threads=1).disp.metadata.baseline_m)


@main.command(epilog=DEPTH_EXAMPLES, context_settings=CONTEXT)
@click.option("--data", "data", type=click.Path(path_type=Path), required=True,
              help="KITTI raw root (DATE/DATE_drive_NNNN_sync), or the stereo 2015 root for --split kitti.")
@click.option("--split", "split", required=True,
              help="eigen (697 Eigen test images), kitti (200 stereo 2015 images), object (every frame of a "
                   "KITTI object layout with a scan), plain (every left frame of a plain stereo folder with a "
                   "depth/ PNG) or a split file.")
@click.option("--pred", "pred_path", type=click.Path(path_type=Path), default=None,
              help="Saved predictions: undemon-infer depth's --out folder, or a .npy / .npz (see below).")
@click.option("--pred-kind", type=click.Choice(["auto", "disp", "depth"]), default="auto", show_default=True,
              help="What a --pred .npy holds: auto = depth (metres) for *_depth.npy and folders, disparity "
                   "(fraction of width) otherwise.")
@model_option("to run when --pred is not given")
@click.option("--gt-source", type=click.Choice(["velodyne", "png"]), default="velodyne", show_default=True,
              help="Raw split ground truth: projected velodyne scans or proj_depth/groundtruth PNGs.")
@click.option("--velodyne-offset", type=click.Choice(["1", "0"]), default="1", show_default=True,
              help="Pixel of a projected velodyne point: round(u) - 1 (1, the KITTI devkit / monodepth "
                   "convention of the published numbers) or round(u) (0, plain 0-based pixels; the "
                   "synthetic generator's scans).")
@click.option("--min-depth", type=float, default=1e-3, show_default=True, help="Metres.")
@click.option("--max-depth", type=float, default=80.0, show_default=True, help="Metres (the paper: 80 and 50).")
@click.option("--crop", type=click.Choice(["garg", "eigen", "none"]), default="garg", show_default=True,
              help="Evaluation crop of the raw split (the KITTI split uses every pixel with a ground-truth "
                   "disparity, not capped at --max-depth, as monodepth does).")
@click.option("--median-scaling", is_flag=True, default=False,
              help="Scale each prediction by median(gt) / median(pred) (monocular comparisons).")
@click.option("--baseline", type=float, default=None,
              help="Baseline in metres for disparity -> depth [--pred: each frame's calibration; "
                   "a model: its training baseline].")
@click.option("--json", "json_path", type=click.Path(path_type=Path), default=None, help="Write the metrics here.")
@mirror_option("depth")
@run_cli
def depth(data: Path, split: str, pred_path: Path | None, pred_kind: str, model: Path | None, gt_source: str,
          velodyne_offset: str, min_depth: float,
          max_depth: float, crop: str, median_scaling: bool, baseline: float | None,
          json_path: Path | None, mirror_average: bool) -> None:
    """Depth metrics (Abs Rel, Sq Rel, RMSE, RMSE log, delta < 1.25^k; D1-all on the KITTI split)."""
    from undemon.cli.common import log, progress
    from undemon.eval.depth_eval import DepthProtocol, evaluate_depth, open_depth_split
    from undemon.eval.predictions import model_predictor, predictor_for
    from undemon.eval.report import write_json
    from undemon.eval.tables import format_depth_table

    if not 0 < min_depth < max_depth:
        raise BadInputError(f"--min-depth {min_depth} and --max-depth {max_depth}: need 0 < min < max")
    if baseline is not None and not baseline > 0:
        raise BadInputError(f"--baseline must be positive, got {baseline}")
    if mirror_average and pred_path is not None:
        raise BadInputError("--mirror-average runs the model; it does not apply to --pred predictions")
    check_output_files(json_path)
    split_data = open_depth_split(data, split)
    protocol = DepthProtocol(min_depth, max_depth, crop, median_scaling, gt_source, int(velodyne_offset), baseline)
    if pred_path is not None:
        back = baseline if baseline is not None or not split_data.stereo else _model_disparity_baseline(model)
        predict = predictor_for(pred_path, split_data.image_stems(), pred_kind, disparity_baseline_m=back, log=log)
    else:
        from undemon.runtime.bundle import ModelBundle
        from undemon.runtime.depth import DepthEstimator

        estimator = DepthEstimator(ModelBundle.load(model, need=("disp",)), mirror_average=mirror_average)
        predict = model_predictor(estimator.file_disparity_fraction,
                                  baseline if baseline is not None else float(estimator.metadata.baseline_m))
    result = evaluate_depth(split_data, predict, protocol,
                            wrap=lambda samples, total: progress(samples, total=total, label="depth"))
    stereo = split_data.stereo
    row = f"kitti {max_depth:g} m" if stereo else f"{crop} {max_depth:g} m"
    if median_scaling:
        row += " (median)"
    click.echo(f"depth: {counted(len(result.per_image), 'image')}, split {split}, ground truth "
               f"{split_data.truth(protocol)}")
    click.echo(format_depth_table({row: result.mean}))
    if median_scaling:
        scales = result.median_scales()
        click.echo(f"median scale: mean {np.mean(scales):.4f}, std {np.std(scales):.4f}")
    if json_path is not None:
        payload: dict[str, Any] = dict(result.mean)
        payload.update({"split": split, "crop": "none" if stereo else crop, "min_depth": min_depth,
                        "max_depth": max_depth, "median_scaling": median_scaling,
                        "gt_source": "disparity" if stereo else gt_source, "per_image": result.per_image})
        payload["num_images"] = int(payload["num_images"])
        write_json(json_path, payload)
        click.echo(f"wrote {json_path}", err=True)


if __name__ == "__main__":
    main()
