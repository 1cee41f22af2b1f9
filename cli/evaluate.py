"""`undemon-eval`: the paper's depth (Eigen / KITTI split) and pose (ATE, RPE, devkit) benchmarks."""

from __future__ import annotations

import json
import math
import re
from collections.abc import Callable
from pathlib import Path
from typing import Any

import click
import numpy as np

from undemon.cli.common import check_output_files, run_cli
from undemon.errors import BadInputError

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
camera in the first frame's coordinates, metres). JSON keys (the mean over sequences at the
top level, each sequence under "sequences"): ate_snippet_m, re_snippet_rad, ate_se3_rmse_m,
ate_sim3_rmse_m, rpe_trans_rmse_m, rpe_rot_rmse_deg, t_err_pct, r_err_deg_per_100m
(NaN is written as null; the devkit errors need a path longer than 100 m).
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
\b
Predictions: .npy [N, H, W] disparities as a fraction of image width (network output), one per
split line in split order; .npz with "disp" (same) or "depth" ([N, H, W] metres). Disparities are
resized to each ground-truth image and converted with that frame's camera from
calib_cam_to_cam.txt: depth = f_x * b / (d * W). Without --pred, the model (--model, or the
bundled one) is run on each split image; its disparity is converted the same way with the
model's training baseline b. JSON keys: abs_rel, sq_rel, rmse, rmse_log, d1, d2, d3
(+ d1_all on the KITTI split), num_images, per_image.
"""


def _jsonable(value: Any) -> Any:
    """NaN / inf -> None, numpy scalars -> Python numbers, recursively."""
    if isinstance(value, dict):
        return {k: _jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_jsonable(v) for v in value]
    if isinstance(value, (np.floating, float)):
        f = float(value)
        return f if math.isfinite(f) else None
    if isinstance(value, np.integer):
        return int(value)
    return value


def _write_json(path: Path, payload: dict[str, Any]) -> None:
    from undemon.atomic import atomic_write_text

    atomic_write_text(path, json.dumps(_jsonable(payload), indent=2, allow_nan=False) + "\n")
    click.echo(f"wrote {path}", err=True)


@click.group(epilog=GROUP_EXAMPLES, context_settings=CONTEXT)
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


def _sequence_images(seq_dir: Path) -> list[Path]:
    """Image files of a sequence folder in frame order (``DIR``, ``DIR/image_2`` or ``DIR/image_02/data``)."""
    from undemon.runtime.image import IMAGE_SUFFIXES

    seq_dir = Path(seq_dir)
    if not seq_dir.is_dir():
        raise BadInputError(f"{seq_dir}: sequence folder not found")
    for folder in (seq_dir / "image_2", seq_dir / "image_02" / "data", seq_dir):
        files = sorted(p for p in folder.glob("*") if p.suffix.lower() in IMAGE_SUFFIXES) if folder.is_dir() else []
        if files:
            return files
    raise BadInputError(f"{seq_dir}: no images (looked in image_2/, image_02/data/ and the folder itself)")


def _poses_from_model(seq_dir: Path, model: Path | None) -> np.ndarray:
    """Camera-to-world poses [N, 4, 4] of the runtime's odometry over the images of ``seq_dir``."""
    from undemon.cli.common import progress
    from undemon.runtime.bundle import ModelBundle
    from undemon.runtime.image import read_image
    from undemon.runtime.motion import PoseNetSource
    from undemon.runtime.odometry import chain_trajectory

    files = _sequence_images(seq_dir)
    source = PoseNetSource(ModelBundle.load(model, need=("pose",)))
    frames = (read_image(p) for p in progress(files, label="odometry"))
    return np.stack(list(chain_trajectory(source, frames)))


def _save_plot(path: Path, panels: list[tuple[str, np.ndarray, np.ndarray]], size: int = 640) -> None:
    """One top-view (x-z, metres) panel per (name, gt [N,4,4], pred [N,4,4]), side by side, atomically."""
    import cv2

    from undemon.atomic import atomic_path
    from undemon.errors import OutputError
    from undemon.runtime.plot import draw_trajectory

    canvas = np.concatenate([draw_trajectory(P[:, :3, 3], G[:, :3, 3], size=size, title=f"sequence {name}")
                             for name, G, P in panels], axis=1)
    with atomic_path(path) as tmp:
        try:
            ok = cv2.imwrite(str(tmp), canvas)
        except cv2.error:
            ok = False
        if not ok:
            raise OutputError(f"{path}: cannot write the plot (use a .png or .jpg name in a writable folder)")


@main.command(epilog=POSE_EXAMPLES, context_settings=CONTEXT)
@click.option("--gt", "gts", multiple=True, required=True, type=click.Path(path_type=Path),
              help="Ground-truth KITTI pose file; repeat for several sequences.")
@click.option("--pred", "preds", multiple=True, type=click.Path(path_type=Path),
              help="Predicted KITTI pose file, one per --gt, same frames.")
@click.option("--seq", "names", multiple=True, help="Sequence name per --gt for the table [file stem].")
@click.option("--seq-dir", "seq_dir", type=click.Path(path_type=Path), default=None,
              help="Instead of --pred: run the model's odometry over this image folder (one --gt).")
@click.option("--model", type=click.Path(path_type=Path), default=None,
              help="Model bundle folder for --seq-dir [the bundled model].")
@click.option("--snippet", type=click.IntRange(2, 20), default=3, show_default=True,
              help="Frames per snippet for the snippet ATE (the paper: 3; ablation 2 and 5).")
@click.option("--scale-align", is_flag=True, default=False,
              help="Fit a least-squares scale per snippet (SfMLearner); metric models need none.")
@click.option("--json", "json_path", type=click.Path(path_type=Path), default=None, help="Write the metrics here.")
@click.option("--plot", "plot_path", type=click.Path(path_type=Path), default=None,
              help="Write a top-view (x-z) figure of ground truth and prediction, one panel per sequence.")
@run_cli
def pose(gts: tuple[Path, ...], preds: tuple[Path, ...], names: tuple[str, ...], seq_dir: Path | None,
         model: Path | None, snippet: int, scale_align: bool, json_path: Path | None,
         plot_path: Path | None) -> None:
    """Pose metrics of predicted trajectories against KITTI ground truth, per sequence and mean."""
    from undemon.eval.pose_metrics import POSE_METRIC_KEYS, evaluate_trajectory
    from undemon.eval.tables import format_pose_table, mean_over_sequences

    if seq_dir is not None:
        if preds or len(gts) != 1:
            raise BadInputError("--seq-dir takes exactly one --gt and no --pred")
    elif len(preds) != len(gts):
        raise BadInputError(f"{len(gts)} --gt file(s) but {len(preds)} --pred file(s): give one --pred per --gt")
    if names and len(names) != len(gts):
        raise BadInputError(f"{len(names)} --seq name(s) for {len(gts)} --gt file(s)")
    check_output_files(json_path, plot_path)
    seq_names = list(names) if names else [Path(g).stem for g in gts]
    if len(set(seq_names)) != len(seq_names):
        seq_names = [f"{i}:{n}" for i, n in enumerate(seq_names)]

    per_seq: dict[str, dict[str, Any]] = {}
    panels = []
    for i, (name, gt_path) in enumerate(zip(seq_names, gts)):
        G = _read_poses(gt_path)
        if seq_dir is not None:
            P = _poses_from_model(seq_dir, model)
            pred_src = str(seq_dir)
        else:
            P = _read_poses(preds[i])
            pred_src = str(preds[i])
        if P.shape[0] != G.shape[0]:
            raise BadInputError(f"{pred_src}: {P.shape[0]} poses, but {gt_path} has {G.shape[0]}")
        if G.shape[0] < snippet:
            raise BadInputError(f"{gt_path}: {G.shape[0]} poses, fewer than --snippet {snippet}")
        m = evaluate_trajectory(G, P, snippet=snippet, scale_align=scale_align)
        m["gt"], m["pred"] = str(gt_path), pred_src
        per_seq[name] = m
        panels.append((f"{name}", G, P))
        for note in m["notes"]:
            click.echo(f"note: {name}: {note}", err=True)

    click.echo(f"pose: {len(per_seq)} sequence(s), {snippet}-frame snippets"
               f"{', scale-aligned' if scale_align else ', no scale fit (metric)'}")
    click.echo(format_pose_table(per_seq))
    if json_path is not None:
        payload: dict[str, Any] = dict(mean_over_sequences(per_seq, POSE_METRIC_KEYS))
        payload.update({"snippet": snippet, "scale_align": scale_align, "sequences": per_seq})
        _write_json(json_path, payload)
    if plot_path is not None:
        _save_plot(plot_path, panels)
        click.echo(f"wrote {plot_path}", err=True)


# ---------------------------------------------------------------------------------------- depth


def _split_entries(split: str) -> tuple[str, list[Any]]:
    """("raw", SplitEntry list) or ("stereo2015", relative image paths) for --split."""
    from undemon.formats import packaged_split, read_split

    if split == "eigen":
        path = Path(packaged_split("test_files_eigen.txt"))
    elif split == "kitti":
        path = Path(packaged_split("test_files_stereo.txt"))
    else:
        path = Path(split)
        if not path.is_file():
            raise BadInputError(f"{path}: split file not found (or use eigen / kitti)")
    lines = [ln.strip() for ln in path.read_text().splitlines() if ln.strip()]
    if not lines:
        raise BadInputError(f"{path}: split file is empty")
    if all(re.fullmatch(r"(.*/)?image_2/\d+_\d+\.png", ln) for ln in lines):  # training/image_2/000000_10.png
        return "stereo2015", lines
    return "raw", list(read_split(path))


Predictor = Callable[[int, Any], tuple[np.ndarray, np.ndarray]]


def _file_predictor(pred_path: Path, count: int) -> Predictor:
    """predict(i, sample) -> (depth m, disparity px) at the sample's size from a saved .npy / .npz."""
    from undemon.eval.depth_data import disparity_to_depth, load_predictions

    maps, kind = load_predictions(pred_path)
    if maps.shape[0] != count:
        raise BadInputError(f"{pred_path}: {maps.shape[0]} predictions, but the split has {count} images")

    def predict(i: int, s: Any) -> tuple[np.ndarray, np.ndarray]:
        m = np.asarray(maps[i], dtype=np.float32)
        if kind == "disp":
            return disparity_to_depth(m, s)
        import cv2

        d = m if m.shape == (s.height, s.width) else cv2.resize(m, (s.width, s.height))
        with np.errstate(divide="ignore"):
            return d, (s.fx * s.baseline / d).astype(np.float32)

    return predict


def _model_predictor(model: Path | None, baseline: float | None) -> Predictor:
    """predict(i, sample) from the runtime's disparity model.

    The network's disparity (fraction of width) is resized to the ground truth and converted
    with the frame's f_x and the model's training baseline (or ``baseline``).
    """
    from undemon.eval.depth_data import disparity_to_depth
    from undemon.runtime.bundle import ModelBundle
    from undemon.runtime.depth import DepthEstimator
    from undemon.runtime.image import read_image

    estimator = DepthEstimator(ModelBundle.load(model, need=("disp",)))
    b = baseline if baseline is not None else float(estimator.metadata.baseline_m)

    def predict(i: int, s: Any) -> tuple[np.ndarray, np.ndarray]:
        s.baseline = b
        return disparity_to_depth(estimator.disparity_fraction(read_image(s.image)), s)

    return predict


@main.command(epilog=DEPTH_EXAMPLES, context_settings=CONTEXT)
@click.option("--data", "data", type=click.Path(path_type=Path), required=True,
              help="KITTI raw root (DATE/DATE_drive_NNNN_sync), or the stereo 2015 root for --split kitti.")
@click.option("--split", "split", required=True,
              help="eigen (697 Eigen test images), kitti (200 stereo 2015 images) or a split file.")
@click.option("--pred", "pred_path", type=click.Path(path_type=Path), default=None,
              help="Saved predictions .npy / .npz (see below), one map per split line.")
@click.option("--model", type=click.Path(path_type=Path), default=None,
              help="Model bundle to run when --pred is not given [the bundled model].")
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
@run_cli
def depth(data: Path, split: str, pred_path: Path | None, model: Path | None, gt_source: str,
          velodyne_offset: str, min_depth: float,
          max_depth: float, crop: str, median_scaling: bool, baseline: float | None,
          json_path: Path | None) -> None:
    """Depth metrics (Abs Rel, Sq Rel, RMSE, RMSE log, delta < 1.25^k; D1-all on the KITTI split)."""
    from undemon.cli.common import progress
    from undemon.eval.depth_data import raw_depth_samples, stereo2015_samples
    from undemon.eval.depth_metrics import d1_all, evaluate_depth_map, mean_depth_metrics
    from undemon.eval.tables import format_depth_table

    if not Path(data).is_dir():
        raise BadInputError(f"{data}: data folder not found")
    if not 0 < min_depth < max_depth:
        raise BadInputError(f"--min-depth {min_depth} and --max-depth {max_depth}: need 0 < min < max")
    if baseline is not None and not baseline > 0:
        raise BadInputError(f"--baseline must be positive, got {baseline}")
    check_output_files(json_path)
    kind_split, entries = _split_entries(split)
    stereo = kind_split == "stereo2015"
    predict = _file_predictor(pred_path, len(entries)) if pred_path is not None else _model_predictor(model, baseline)
    samples = stereo2015_samples(data, entries) if stereo else \
        raw_depth_samples(data, entries, gt_source, int(velodyne_offset))

    # one image at a time: ground truth and prediction maps are not kept (697 x 375 x 1242 on KITTI)
    per: list[dict[str, Any]] = []
    for i, s in enumerate(progress(samples, total=len(entries), label="depth")):
        if baseline is not None:
            s.baseline = baseline
        pred_depth, pred_disp_px = predict(i, s)
        m: dict[str, Any] = {"name": s.name}
        if stereo:
            # monodepth's KITTI split: every pixel with a disparity, ground truth not capped
            m.update(evaluate_depth_map(s.gt_depth, pred_depth, min_depth, max_depth, None, median_scaling,
                                        mask=s.gt_disp_px > 0, name=s.name, cap_gt=False))
            m["d1_all"] = d1_all(s.gt_disp_px, pred_disp_px)
        else:
            m.update(evaluate_depth_map(s.gt_depth, pred_depth, min_depth, max_depth, crop, median_scaling,
                                        name=s.name))
        per.append(m)
    mean = mean_depth_metrics(per, max_depth)
    if stereo:
        mean["d1_all"] = float(np.mean([m["d1_all"] for m in per]))
    row = f"kitti {max_depth:g} m" if stereo else f"{crop} {max_depth:g} m"
    if median_scaling:
        row += " (median)"
    click.echo(f"depth: {len(per)} images, split {split}, ground truth "
               f"{'stereo 2015 disparity' if stereo else gt_source}")
    click.echo(format_depth_table({row: mean}))
    if median_scaling:
        scales = [m["scale"] for m in per if m["valid_px"] > 0]
        click.echo(f"median scale: mean {np.mean(scales):.4f}, std {np.std(scales):.4f}")
    if json_path is not None:
        payload: dict[str, Any] = dict(mean)
        payload.update({"split": split, "crop": "none" if stereo else crop, "min_depth": min_depth,
                        "max_depth": max_depth, "median_scaling": median_scaling,
                        "gt_source": "disparity" if stereo else gt_source, "per_image": per})
        payload["num_images"] = int(payload["num_images"])
        _write_json(json_path, payload)


if __name__ == "__main__":
    main()
