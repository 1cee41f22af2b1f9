"""Real streets, per frame: a model's metric depth and ego-motion on real KITTI data, and where the error is.

One command scores a model folder on a ``real_kitti`` data folder (measuring only; never train or
tune on it) and writes one output folder:

1. the object-layout frames (``object_training/``: image_2, velodyne, calib, label_2) against their
   LiDAR scans, each frame with its own calibration, as ``undemon-eval depth --split object`` does
   (Garg crop, 1e-3..80 m, no median scaling; median scaling per frame as a second line): Abs Rel,
   Sq Rel, RMSE, d1 and the median ratio LiDAR / prediction, as the mean over frames (the protocol),
   over all pixels pooled, and per frame;
2. the pooled error broken down by LiDAR range, above / below the horizon (the principal point's
   row) and by content (people, near and far vehicles of the 2D boxes of label_2, thin structure
   found in the LiDAR itself, the rest);
3. the stereo 2012 pair (``stereo2012/``): colour and grey (a grey PNG is read as one channel and
   fed as three equal channels, as the runtime does) against disp_occ as depth fx B / d, every pixel
   under 80 m and under the Garg crop;
4. two baselines beside the model in every table: the mean depth per image row of a synthetic
   training drive (``--row-mean`` .npz of ``benchmarks/row_mean_baseline.py``, else fitted on a
   drive ``undemon-synth`` renders for the purpose) and one constant depth, the median of that
   drive's ground-truth depths;
5. the grey drive (``odometry_grey_0x/``): ``Model.odometry`` against poses.txt beside "standing
   still" and "constant speed straight ahead at the true mean speed".

Usage:
    python benchmarks/real_streets.py --data REAL_KITTI [--model DIR] [--out FOLDER]
        [--precision fp32] [--backend auto] [--mirror-average] [--row-mean TRAIN.npz] [--constant-depth M]
        [--synth ROOT]
Writes OUT/frame_NNNNNN.png (image | LiDAR | prediction | error), OUT/stereo_colour.png,
OUT/stereo_grey.png, OUT/drive_trajectory.png, OUT/summary.md, OUT/figures.json and
OUT/run-YYYY-MM-DD-HHMM.txt (the raw stdout with the machine and the command). OUT defaults to
benchmarks/real-streets-YYYY-MM-DD-HHMM; an existing folder is never written into.
"""

from __future__ import annotations

import argparse
import datetime as dt
import json
import shlex
import subprocess
import sys
import tempfile
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np

from undemon import backend_names, precision
from undemon.atomic import atomic_path, atomic_write_text
from undemon.camera import Camera
from undemon.cpu import cpu_model_name
from undemon.disparity import depth_from_disparity_px, invalid_mask
from undemon.errors import BadInputError, OutputError, UndemonError, first_line
from undemon.eval.depth_data import object_samples, object_split
from undemon.eval.depth_metrics import crop_mask, evaluate_depth_map, evaluate_depth_maps
from undemon.plots import draw_trajectory
from undemon.eval.pose_metrics import evaluate_trajectory, path_length
from undemon.eval.report import jsonable
from undemon.formats import read_depth_png, read_disparity_png, read_kitti_poses, read_object_calib, read_split
from undemon.formats import stereo_from_projections
from undemon.formats._text import parse_key_values
from undemon.formats.image import read_image
from undemon.model_format import INT8_FILES
from undemon.preprocess import to_rgb8

MIN_DEPTH, MAX_DEPTH = 1e-3, 80.0  # metres: the Eigen protocol's range
RANGES_M: tuple[tuple[float, float], ...] = ((0.0, 10.0), (10.0, 20.0), (20.0, 40.0), (40.0, 80.0))
VEHICLES = ("Car", "Van", "Truck", "Tram")
PEOPLE = ("Pedestrian", "Cyclist")
NEAR_VEHICLE_M = 20.0  # a vehicle is "near" when its label's 3D location z is under this (metres)
BOX_DEPTH_MARGIN_M = 0.5  # a box pixel is on its object within the 3D box's depth span plus this (metres)
THIN_INNER_PX, THIN_OUTER_PX, THIN_RATIO, THIN_MIN_SIDE = 8, 20, 0.7, 2
THIN_RULE = (f"thin structure: a LiDAR pixel at most {THIN_RATIO:.0%} of the median of the LiDAR depths "
             f"{THIN_INNER_PX}-{THIN_OUTER_PX} px to its left and of those to its right on the same row (each "
             f"side at least {THIN_MIN_SIDE} points): narrow foreground such as poles, trunks, sign posts")
CONTENT_RULE = (f"content (precedence in this order): people = inside a 2D box of {'/'.join(PEOPLE)}; vehicles = "
                f"inside a 2D box of {'/'.join(VEHICLES)}, near if the label's z < {NEAR_VEHICLE_M:.0f} m; a box "
                f"pixel counts only within its 3D box's depth span (z +- half the length-width diagonal "
                f"+ {BOX_DEPTH_MARGIN_M} m), else it is background; then thin structure; then the rest. A frame "
                "without label_2 has its non-thin pixels in 'rest (unlabelled frame)'")
SYNTH_ARGS = ("--layout", "raw", "--sequences", "4", "--frames", "20", "--height", "128", "--width", "256",
              "--seed", "0", "--preset", "train", "--workers", "2")
FIGURE_SCALE = 0.5  # figures at half the image's size (small files to commit)
LINES: list[str] = []  # the raw stdout of this run, written into run-*.txt


def say(text: str = "") -> None:
    """Print a line and keep it for the run's raw output file."""
    print(text, flush=True)
    LINES.append(text)


@dataclass(frozen=True)
class Box:
    """One label_2 object: type, 2D box (pixels, left top right bottom), 3D location z and the
    half length-width diagonal (metres)."""

    kind: str
    box: tuple[float, float, float, float]
    z_m: float
    half_diag_m: float


@dataclass
class Frame:
    """One scored image: its name, path, BGR view, ground-truth depth ([H, W] metres, 0 = none),
    camera at its size and labels (None: none given)."""

    name: str
    image_path: Path
    bgr: np.ndarray
    gt: np.ndarray
    camera: Camera
    labels: list[Box] | None
    masks: dict | None = None  # breakdown_masks by crop, computed once


def read_labels(path: Path) -> list[Box]:
    """KITTI label_2 lines -> boxes (type, 2D box in pixels, location z and half diagonal in metres)."""
    boxes = []
    for lineno, line in enumerate(path.read_text(encoding="utf-8").splitlines(), start=1):
        parts = line.split()
        if not parts:
            continue
        if len(parts) < 15:
            raise BadInputError(f"{path}: line {lineno}: {len(parts)} fields, a KITTI label has 15")
        try:
            values = [float(v) for v in parts[1:15]]
        except ValueError:
            raise BadInputError(f"{path}: line {lineno}: a field is not a number") from None
        box = (values[3], values[4], values[5], values[6])
        boxes.append(Box(parts[0], box, values[12], 0.5 * float(np.hypot(values[8], values[9]))))
    return boxes


def bgr_view(path: Path) -> np.ndarray:
    """BGR uint8 view [H, W, 3] of an image file read by the package's reader (grey replicated)."""
    return np.ascontiguousarray(to_rgb8(read_image(path))[:, :, ::-1])


def load_object_frames(folder: Path) -> list[Frame]:
    """Every frame of an object-layout folder with a scan: ground truth as undemon-eval projects it
    (the frame's calib, devkit -1 px offset), the camera of its P2, its label_2 boxes if present."""
    frames = []
    for sample in object_samples(folder, object_split(folder)):
        image = Path(sample.image)
        P2 = read_object_calib(folder / "calib" / f"{image.stem}.txt")["P2"]
        h, w = sample.gt_depth.shape
        label = folder / "label_2" / f"{image.stem}.txt"
        frames.append(Frame(image.stem, image, bgr_view(image), sample.gt_depth,
                            Camera(P2[0, 0], P2[1, 1], P2[0, 2], P2[1, 2], w, h, source="the frame's P2"),
                            read_labels(label) if label.is_file() else None))
    return frames


def valid_mask(gt: np.ndarray, crop: str | None = "garg") -> np.ndarray:
    """[H, W] bool: the pixels ``evaluate_depth_map`` scores (finite gt in (1e-3, 80) m inside ``crop``)."""
    with np.errstate(invalid="ignore"):
        return np.isfinite(gt) & (gt > MIN_DEPTH) & (gt < MAX_DEPTH) & crop_mask(*gt.shape, crop)


def scored(pred: np.ndarray) -> np.ndarray:
    """Predicted depths (metres) as ``evaluate_depth_map`` counts them: no depth = 80 m, clipped to the range."""
    p = np.asarray(pred, np.float64)
    return np.clip(np.where(invalid_mask(p), MAX_DEPTH, p), MIN_DEPTH, MAX_DEPTH)


def side_median(values: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Median over axis 0 ignoring NaN, and the count of finite values, of a [K, P] array (NaN where none)."""
    ordered = np.sort(values, axis=0)  # NaN sort last
    count = np.isfinite(values).sum(axis=0)
    lo = np.take_along_axis(ordered, np.maximum(count - 1, 0)[None] // 2, axis=0)[0]
    hi = np.take_along_axis(ordered, (count // 2)[None], axis=0)[0]
    return np.where(count > 0, 0.5 * (lo + hi), np.nan), count


def thin_mask(gt: np.ndarray) -> np.ndarray:
    """[H, W] bool: LiDAR pixels of thin structure (see ``THIN_RULE``), from the ground truth alone."""
    h, w = gt.shape
    depth = np.where(gt > 0, gt, np.nan).astype(np.float32)
    pad = np.pad(depth, ((0, 0), (THIN_OUTER_PX, THIN_OUTER_PX + 1)), constant_values=np.nan)
    rows, cols = np.nonzero(gt > 0)
    offsets = np.arange(THIN_INNER_PX, THIN_OUTER_PX + 1)[:, None]
    ok = np.ones(rows.size, bool)
    for side in (-1, 1):
        median, count = side_median(pad[rows[None], cols[None] + THIN_OUTER_PX + side * offsets])
        with np.errstate(invalid="ignore"):
            ok &= (count >= THIN_MIN_SIDE) & (depth[rows, cols] <= THIN_RATIO * median)
    out = np.zeros((h, w), bool)
    out[rows[ok], cols[ok]] = True
    return out


def content_masks(frame: Frame, valid: np.ndarray) -> dict[str, np.ndarray]:
    """Partition of ``valid`` by content (see ``CONTENT_RULE``): people, vehicles near / far, thin, rest."""
    h, w = valid.shape
    taken = np.zeros((h, w), bool)
    out: dict[str, np.ndarray] = {}
    groups = (("people", PEOPLE, None), ("vehicles near (z < 20 m)", VEHICLES, True),
              ("vehicles far (z >= 20 m)", VEHICLES, False))
    for key, kinds, near in groups:
        mask = np.zeros((h, w), bool)
        for b in frame.labels or []:
            if b.kind not in kinds or (near is not None and (b.z_m < NEAR_VEHICLE_M) != near):
                continue
            x0, y0, x1, y1 = (int(np.floor(b.box[0])), int(np.floor(b.box[1])), int(np.ceil(b.box[2])) + 1,
                              int(np.ceil(b.box[3])) + 1)
            box = np.zeros((h, w), bool)
            box[max(y0, 0):min(y1, h), max(x0, 0):min(x1, w)] = True
            span = b.half_diag_m + BOX_DEPTH_MARGIN_M
            mask |= box & (np.abs(frame.gt - b.z_m) <= span)
        out[key] = mask & valid & ~taken
        taken |= out[key]
    out["thin structure"] = thin_mask(frame.gt) & valid & ~taken
    taken |= out["thin structure"]
    rest = "rest" if frame.labels is not None else "rest (unlabelled frame)"
    out["rest"], out["rest (unlabelled frame)"] = np.zeros((h, w), bool), np.zeros((h, w), bool)
    out[rest] = valid & ~taken
    return out


def breakdown_masks(frame: Frame, crop: str | None = "garg") -> dict[str, dict[str, np.ndarray]]:
    """Three partitions of a frame's scored pixels: by LiDAR range, by horizon, by content (kept on
    the frame: the ground truth decides them, not the method)."""
    frame.masks = {} if frame.masks is None else frame.masks
    if crop in frame.masks:
        return frame.masks[crop]
    valid = valid_mask(frame.gt, crop)
    rows = np.arange(frame.gt.shape[0])[:, None]
    ranges = {f"{lo:.0f}-{hi:.0f} m": valid & (frame.gt >= lo) & (frame.gt < hi) for lo, hi in RANGES_M}
    above = rows < frame.camera.cy
    horizon = {"above the horizon": valid & above, "below the horizon": valid & ~above}
    frame.masks[crop] = {"range": ranges, "horizon": horizon, "content": content_masks(frame, valid)}
    return frame.masks[crop]


def region_metrics(gts: Sequence[np.ndarray], preds: Sequence[np.ndarray], masks: Sequence[np.ndarray],
                   scales: Sequence[float] | None = None) -> dict[str, float]:
    """Metrics over the pooled pixels of ``masks`` in several frames (depths in metres; ``scales``
    multiply each frame's prediction first), scored by ``evaluate_depth_map`` as one row of pixels:
    pixels, lidar_median_m, abs_rel, sq_rel, rmse (m), d1, median_ratio (LiDAR / prediction) and
    abs_rel_sum (the region's summed relative error, for its share of the total)."""
    scales = [1.0] * len(gts) if scales is None else scales
    g = np.concatenate([gt[m] for gt, m in zip(gts, masks)]).astype(np.float64)
    p = np.concatenate([pred[m].astype(np.float64) * s for pred, m, s in zip(preds, masks, scales)])
    if g.size == 0:
        nan = float("nan")
        return {"pixels": 0, "lidar_median_m": nan, "abs_rel": nan, "sq_rel": nan, "rmse": nan, "d1": nan,
                "median_ratio": nan, "abs_rel_sum": 0.0}
    m = evaluate_depth_map(g[None], p[None], MIN_DEPTH, MAX_DEPTH, crop=None)
    return {"pixels": int(g.size), "lidar_median_m": float(np.median(g)), "abs_rel": m["abs_rel"],
            "sq_rel": m["sq_rel"], "rmse": m["rmse"], "d1": m["d1"],
            "median_ratio": float(np.median(g / scored(p))), "abs_rel_sum": m["abs_rel"] * g.size}


def frame_metrics(gt: np.ndarray, pred: np.ndarray, median_scaling: bool, crop: str | None = "garg") -> dict[str, float]:
    """``evaluate_depth_map`` of one frame plus the median ratio LiDAR / prediction (after the scaling)."""
    m = evaluate_depth_map(gt, pred, MIN_DEPTH, MAX_DEPTH, crop=crop, median_scaling=median_scaling)
    valid = valid_mask(gt, crop)
    m["median_ratio"] = float(np.median(gt[valid] / scored(pred[valid].astype(np.float64) * m["scale"])))
    return m


def score_method(frames: Sequence[Frame], preds: Sequence[np.ndarray]) -> dict:
    """Every figure of one method on the LiDAR frames: mean over frames (undemon-eval's protocol),
    pooled pixels, per frame (each also median-scaled) and the pooled breakdowns."""
    gts = [f.gt for f in frames]
    out: dict = {}
    for tag, ms in (("", False), ("_median_scaled", True)):
        mean, per = evaluate_depth_maps(gts, preds, MIN_DEPTH, MAX_DEPTH, crop="garg", median_scaling=ms)
        scales = [m["scale"] for m in per]
        valid = [valid_mask(g) for g in gts]
        mean["median_ratio"] = region_metrics(gts, preds, valid, scales)["median_ratio"]
        out["mean" + tag] = mean
        out["pooled" + tag] = region_metrics(gts, preds, valid, scales)
        for f, p in zip(frames, preds):
            out.setdefault("per_frame", {}).setdefault(f.name, {})["metric" + tag] = frame_metrics(f.gt, p, ms)
    out["breakdown"] = breakdown(frames, preds)
    return out


def breakdown(frames: Sequence[Frame], preds: Sequence[np.ndarray], crop: str | None = "garg") -> dict:
    """Pooled metrics of each region of each partition (no scaling), with its share of the pixels
    and of the summed relative error."""
    masks = [breakdown_masks(f, crop) for f in frames]
    gts = [f.gt for f in frames]
    total = region_metrics(gts, preds, [valid_mask(g, crop) for g in gts])
    out: dict = {}
    for group, regions in masks[0].items():
        out[group] = {}
        for region in regions:
            r = region_metrics(gts, preds, [m[group][region] for m in masks])
            r["pixel_share"] = r["pixels"] / total["pixels"]
            r["error_share"] = r["abs_rel_sum"] / total["abs_rel_sum"]
            out[group][region] = r
    return out


def baseline_maps(frames: Sequence[Frame], row_mean: np.ndarray, constant_m: float) -> dict[str, list[np.ndarray]]:
    """The two image-blind baselines at each frame's size: the training rows' mean depth (the
    [H0, W0] map resized, as benchmarks/real_frame.py does) and one constant depth (metres)."""
    rows, const = [], []
    for f in frames:
        h, w = f.gt.shape
        rows.append(cv2.resize(row_mean.astype(np.float32), (w, h), interpolation=cv2.INTER_LINEAR))
        const.append(np.full((h, w), constant_m, np.float32))
    return {"row mean": rows, "constant": const}


def load_stereo(folder: Path) -> tuple[list[Frame], float, float]:
    """The stereo 2012 pair's left colour and grey views with disp_occ as depth (fx B / d; 0 = none),
    and (fx px, baseline m) of its P0 / P1."""
    calibs = sorted((folder / "calib").glob("*.txt"))
    if not calibs:
        raise BadInputError(f"{folder / 'calib'}: no calibration file (stereo 2012 layout: calib/NNNNNN.txt)")
    raw = parse_key_values(calibs[0], "calibration")
    if "P0" not in raw or "P1" not in raw:
        raise BadInputError(f"{calibs[0]}: missing P0 or P1 (not a KITTI stereo 2012 calibration?)")
    P0, P1 = raw["P0"].reshape(3, 4), raw["P1"].reshape(3, 4)
    fx, fy, cx, cy, baseline = stereo_from_projections(P0, P1, str(calibs[0]))
    stem = calibs[0].stem
    disp_path = folder / "disp_occ" / f"{stem}_10.png"
    if not disp_path.is_file():
        raise BadInputError(f"{disp_path}: ground-truth disparity not found")
    disp = read_disparity_png(disp_path)
    gt = np.nan_to_num(depth_from_disparity_px(disp, fx, baseline), nan=0.0).astype(np.float32)
    h, w = gt.shape
    camera = Camera(fx, fy, cx, cy, w, h, source=f"{calibs[0].name} P0")
    frames = []
    for name, sub in (("colour", "colored_0"), ("grey", "image_0")):
        path = folder / sub / f"{stem}_10.png"
        frames.append(Frame(name, path, bgr_view(path), gt, camera, None))
    return frames, fx, baseline


def view_alignment(a_bgr: np.ndarray, b_bgr: np.ndarray, max_shift_px: int = 10) -> dict[str, float]:
    """How two views of one scene line up: the horizontal shift (pixels, -10..10) of the best normalised
    cross-correlation of their grey levels, that correlation, and the one at zero shift."""
    a, b = (cv2.cvtColor(v, cv2.COLOR_BGR2GRAY).astype(np.float64) for v in (a_bgr, b_bgr))
    m = max_shift_px

    def ncc(shift: int) -> float:
        x, y = a[:, m + shift: a.shape[1] - m + shift], b[:, m: b.shape[1] - m]
        x, y = x - x.mean(), y - y.mean()
        return float((x * y).sum() / np.sqrt((x * x).sum() * (y * y).sum()))

    scores = {s: ncc(s) for s in range(-m, m + 1)}
    best = max(scores, key=scores.get)
    return {"colour_vs_grey_best_shift_px": float(best), "colour_vs_grey_best_ncc": scores[best],
            "colour_vs_grey_ncc_at_0px": scores[0]}


def score_stereo(frames: Sequence[Frame], methods: dict[str, list[np.ndarray]]) -> dict:
    """Abs Rel, d1, median ratio and the range / horizon breakdown of each view and method, with
    every ground-truth pixel under 80 m (crop none) and under the Garg crop."""
    out: dict = {}
    for i, f in enumerate(frames):
        for method, preds in methods.items():
            for crop in ("none", "garg"):
                m = frame_metrics(f.gt, preds[i], False, crop)
                parts = breakdown([f], [preds[i]], crop)
                out.setdefault(f.name, {}).setdefault(method, {})[crop] = {
                    "metrics": m, "range": parts["range"], "horizon": parts["horizon"]}
    return out


def run_drive(model, folder: Path) -> dict:  # undemon.runtime.api.Model
    """Model.odometry on the grey drive against poses.txt, beside standing still and driving straight
    ahead at the true mean speed (metres a frame): evaluate_trajectory's metrics of each."""
    gt = read_kitti_poses(folder / "poses.txt")
    t0 = time.perf_counter()
    traj = model.odometry(folder / "image_0")
    seconds = time.perf_counter() - t0
    if len(traj.poses) != len(gt):
        raise BadInputError(f"{folder / 'poses.txt'}: {len(gt)} poses for {len(traj.poses)} frames of image_0/")
    step = path_length(gt) / (len(gt) - 1)
    still = np.repeat(np.eye(4)[None], len(gt), axis=0)
    straight = still.copy()
    straight[:, 2, 3] = step * np.arange(len(gt))
    rows = {"model": traj.poses, "standing still": still, f"constant speed ({step:.3f} m a frame)": straight}
    calib = folder / "calib_P0_P1.txt"
    camera = np.loadtxt(calib).reshape(-1, 3, 4)[0] if calib.is_file() else None
    return {"poses": rows, "gt": gt, "seconds": seconds, "mean_step_m": step,
            "camera": None if camera is None else {"fx": camera[0, 0], "cx": camera[0, 2], "cy": camera[1, 2]},
            "metrics": {k: evaluate_trajectory(gt, v, snippet=3) for k, v in rows.items()}}


def run_tool(cmd: list[str]) -> str:
    """Run a helper command; its stdout, or UndemonError with the last line of its stderr."""
    done = subprocess.run(cmd, capture_output=True, text=True)
    if done.returncode != 0:
        last = (done.stderr.strip().splitlines() or ["no message"])[-1]
        raise UndemonError(f"{Path(cmd[1] if cmd[0] == sys.executable else cmd[0]).name} failed: {last}")
    return done.stdout.strip()


def training_median_m(root: Path) -> float:
    """Median ground-truth depth (metres, 1e-3..80 m) of an undemon-synth raw root's training split."""
    values = []
    for entry in read_split(root / "splits" / "train_files.txt"):
        d = read_depth_png(root / entry.folder / "proj_depth" / "groundtruth" / "image_02" / f"{entry.frame:010d}.png")
        values.append(d[(d > MIN_DEPTH) & (d < MAX_DEPTH)])
    return float(np.median(np.concatenate(values)))


def fit_baselines(row_mean: Path | None, constant: float | None, synth: Path | None, work: Path) -> tuple[np.ndarray, float, dict]:
    """The row-mean map ([H0, W0] metres) and the constant depth (metres), with where they come
    from: the given .npz / number, else fitted on ``synth`` or on a drive rendered now into ``work``."""
    info: dict = {}
    if (row_mean is None or constant is None) and synth is None:
        synth = work / "synth"
        exe = Path(sys.executable).with_name("undemon-synth")
        cmd = [str(exe if exe.exists() else "undemon-synth"), str(synth), *SYNTH_ARGS]
        run_tool(cmd)
        info["synth_render"] = "undemon-synth SYNTH " + " ".join(SYNTH_ARGS)
    if row_mean is None:
        row_mean = work / "row_mean.npz"
        script = Path(__file__).with_name("row_mean_baseline.py")
        done = run_tool([sys.executable, str(script), str(synth), str(row_mean)])
        info["row_mean"] = f"benchmarks/row_mean_baseline.py on the synthetic drive: {done.replace(str(work), 'WORK')}"
    else:
        info["row_mean"] = f"--row-mean {row_mean.name}"
    if constant is None:
        constant = training_median_m(synth)
        info["constant"] = "median ground-truth depth (1e-3..80 m) of the synthetic drive's training split"
    else:
        info["constant"] = "--constant-depth"
    with np.load(row_mean) as data:
        means = np.asarray(data["depth"][0], np.float32)
    info["constant_m"] = constant
    info["row_profile_m"] = [float(v) for v in np.nanmean(means, axis=1)]
    return means, float(constant), info


def inverse_depth_colour(depth: np.ndarray) -> np.ndarray:
    """BGR magma view of depth (metres) on one inverse-depth scale, 1/80 .. 1/3 1/m."""
    lo, hi = 1.0 / MAX_DEPTH, 1.0 / 3.0
    with np.errstate(divide="ignore", invalid="ignore"):
        x = np.clip((1.0 / scored(depth) - lo) / (hi - lo), 0, 1)
    return cv2.applyColorMap((x * 255).astype(np.uint8), cv2.COLORMAP_MAGMA)


def log_ratio_colour(log_ratio: np.ndarray, limit: float = float(np.log(2.0))) -> np.ndarray:
    """BGR diverging view of log(prediction / truth): blue = too near, white = right, red = too far
    (saturated at +-``limit``, a factor of 2)."""
    t = np.clip(log_ratio / limit, -1, 1)[..., None]
    white, blue, red = np.array([255, 255, 255.0]), np.array([200, 60, 0.0]), np.array([0, 0, 220.0])
    out = np.where(t < 0, white + (blue - white) * -t, white + (red - white) * t)
    return out.astype(np.uint8)


def labelled(panel: np.ndarray, text: str, scale: float = FIGURE_SCALE) -> np.ndarray:
    """The panel resized by ``scale`` (area interpolation) with a caption on a dark strip at its top left."""
    panel = cv2.resize(panel, None, fx=scale, fy=scale, interpolation=cv2.INTER_AREA)
    (w, h), _ = cv2.getTextSize(text, cv2.FONT_HERSHEY_SIMPLEX, 0.45, 1)
    panel[:h + 10, :w + 10] = (0.35 * panel[:h + 10, :w + 10]).astype(np.uint8)
    cv2.putText(panel, text, (5, h + 5), cv2.FONT_HERSHEY_SIMPLEX, 0.45, (255, 255, 255), 1, cv2.LINE_AA)
    return panel


def frame_figure(frame: Frame, pred: np.ndarray, title: str) -> np.ndarray:
    """image | ground truth | prediction | signed log error at the ground-truth pixels (BGR, stacked,
    at ``FIGURE_SCALE`` of the image's size)."""
    has = frame.gt > 0
    sparse = has.mean() < 0.5  # LiDAR: widen each point to 3x3 pixels to be seen
    kernel = np.ones((3, 3), np.uint8)
    shown = cv2.dilate(has.astype(np.uint8), kernel) > 0 if sparse else has
    gt_shown = cv2.dilate(frame.gt.astype(np.float32), kernel) if sparse else frame.gt
    truth = np.zeros_like(frame.bgr)
    truth[shown] = inverse_depth_colour(np.where(shown, gt_shown, MAX_DEPTH))[shown]
    with np.errstate(divide="ignore", invalid="ignore"):
        err = np.log(scored(pred) / np.where(shown, gt_shown, 1.0))
    error = (0.3 * frame.bgr).astype(np.uint8)
    error[shown] = log_ratio_colour(err)[shown]
    return np.vstack([labelled(frame.bgr, title),
                      labelled(truth, "ground truth, inverse depth 1/80..1/3 1/m (magma)"),
                      labelled(inverse_depth_colour(pred), "prediction, same scale"),
                      labelled(error, "log(pred/gt): blue = too near, white = right, red = too far, saturated at x2")])


def write_png(path: Path, image: np.ndarray) -> None:
    """Write a BGR image atomically (OutputError when it cannot)."""
    with atomic_path(path) as tmp:
        if not cv2.imwrite(str(tmp), image):
            raise OutputError(f"{path}: cannot write the figure")


def drive_figure(drive: dict) -> np.ndarray:
    """Top views (x right, z forward; metres) of the model's and the constant-speed path over the truth."""
    gt = drive["gt"][:, :3, 3]
    panels = [draw_trajectory(poses[:, :3, 3], gt, size=640, title=name)
              for name, poses in drive["poses"].items() if name != "standing still"]
    return np.concatenate(panels, axis=1)


def table(header: Sequence[str], rows: Sequence[Sequence[object]]) -> list[str]:
    """Markdown table lines; floats with 3 decimals, NaN as a dash."""
    def cell(v: object) -> str:
        if isinstance(v, float):
            return "-" if not np.isfinite(v) else f"{v:.3f}"
        return str(v)
    return ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)] + \
        ["| " + " | ".join(cell(v) for v in row) + " |" for row in rows] + [""]


def headline_lines(obj: dict) -> list[str]:
    """The nine frames' headline table: each method metric and median-scaled, mean over frames and pooled."""
    rows = []
    for method, r in obj.items():
        for tag, label in (("", "metric"), ("_median_scaled", "median-scaled")):
            mean, pooled = r["mean" + tag], r["pooled" + tag]
            rows.append([method, label, mean["abs_rel"], mean["sq_rel"], mean["rmse"], mean["d1"],
                         pooled["abs_rel"], pooled["rmse"], pooled["d1"], pooled["median_ratio"]])
    return table(["method", "scaling", "Abs Rel", "Sq Rel", "RMSE m", "d1", "pooled Abs Rel", "pooled RMSE m",
                  "pooled d1", "median gt/pred"], rows)


def per_frame_lines(frames: Sequence[Frame], obj: dict, per_frame_parts: dict) -> list[str]:
    """Per frame: the model's figures, its median-scaled Abs Rel, the baselines' Abs Rel, and the
    frame's Abs Rel by range and share of the nine frames' summed error."""
    total = obj["model"]["pooled"]["abs_rel_sum"]
    rows = []
    for f in frames:
        m = obj["model"]["per_frame"][f.name]
        parts = per_frame_parts[f.name]
        metric = m["metric"]
        rows.append([f.name, int(metric["valid_px"]), f"{f.camera.fx:.1f}", metric["abs_rel"], metric["sq_rel"],
                     metric["rmse"], metric["d1"], metric["median_ratio"], m["metric_median_scaled"]["abs_rel"],
                     obj["row mean"]["per_frame"][f.name]["metric"]["abs_rel"],
                     obj["constant"]["per_frame"][f.name]["metric"]["abs_rel"],
                     *[parts["range"][k]["abs_rel"] for k in parts["range"]],
                     parts["total_abs_rel_sum"] / total])
    ranges = [f"Abs Rel {k}" for k in next(iter(per_frame_parts.values()))["range"]]
    return table(["frame", "LiDAR px", "fx px", "Abs Rel", "Sq Rel", "RMSE m", "d1", "median gt/pred",
                  "Abs Rel med-scaled", "row mean Abs Rel", "constant Abs Rel", *ranges, "share of error"], rows)


def breakdown_lines(obj: dict) -> list[str]:
    """The pooled breakdown table: each region's share of pixels and error, the model's figures and
    the baselines' Abs Rel."""
    rows = []
    for group, regions in obj["model"]["breakdown"].items():
        for region, r in regions.items():
            if r["pixels"] == 0:
                continue
            rows.append([group, region, r["pixels"], r["pixel_share"], r["lidar_median_m"], r["abs_rel"], r["sq_rel"],
                         r["rmse"], r["d1"], r["median_ratio"], r["error_share"],
                         obj["row mean"]["breakdown"][group][region]["abs_rel"],
                         obj["constant"]["breakdown"][group][region]["abs_rel"]])
    return table(["partition", "region", "pixels", "share of px", "LiDAR median m", "Abs Rel", "Sq Rel", "RMSE m", "d1",
                  "median gt/pred", "share of error", "row mean Abs Rel", "constant Abs Rel"], rows)


def stereo_lines(stereo: dict) -> list[str]:
    """The stereo pair's table: view, method, crop, pixels, Abs Rel, d1, median ratio, by range and horizon."""
    rows = []
    for view, methods in stereo.items():
        for method, crops in methods.items():
            for crop, r in crops.items():
                m = r["metrics"]
                rows.append([view, method, "every pixel" if crop == "none" else "Garg crop", int(m["valid_px"]),
                             m["abs_rel"], m["d1"], m["median_ratio"], *[x["abs_rel"] for x in r["range"].values()],
                             *[x["abs_rel"] for x in r["horizon"].values()]])
    first = next(iter(next(iter(stereo.values())).values()))["none"]
    return table(["view", "method", "crop", "GT px", "Abs Rel", "d1", "median gt/pred",
                  *[f"Abs Rel {k}" for k in first["range"]], *[f"Abs Rel {k}" for k in first["horizon"]]], rows)


def drive_lines(drive: dict) -> list[str]:
    """The grey drive's table: path length ratio, snippet ATE, full ATE, RPE, t_err of each row."""
    rows = []
    for name, m in drive["metrics"].items():
        rows.append([name, m["length_ratio"], m["ate_snippet_m"], m["re_snippet_rad"], m["ate_se3_rmse_m"],
                     m["rpe_trans_rmse_m"], m["rpe_rot_rmse_deg"], m["t_err_pct"], m["step_corr"]])
    notes = sorted({n for m in drive["metrics"].values() for n in m["notes"]})
    return table(["trajectory", "path length pred/gt", "snippet ATE m (3 frames)", "snippet RE rad", "ATE SE3 m",
                  "RPE m", "RPE deg", "t_err %", "step corr"], rows) + [f"note: {n}" for n in notes] + [""]


def parse_args(argv: Sequence[str] | None) -> argparse.Namespace:
    """The command line (see the module docstring)."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--data", type=Path, required=True,
                    help="the real_kitti folder: object_training/ [stereo2012/] [odometry_grey_0x/]")
    ap.add_argument("--model", type=Path, default=None, help="model folder [the bundled model]")
    ap.add_argument("--out", type=Path, default=None,
                    help="output folder, must not exist [benchmarks/real-streets-YYYY-MM-DD-HHMM]")
    ap.add_argument("--precision", choices=precision.CHOICES, default="fp32",
                    help="arithmetic [fp32: figures that compare across CPUs]")
    ap.add_argument("--backend", choices=backend_names.CHOICES, default="auto")
    ap.add_argument("--mirror-average", action="store_true",
                    help="the depth network also on the mirrored input, the two maps averaged (as undemon-infer)")
    ap.add_argument("--row-mean", type=Path, default=None,
                    help="row-mean baseline .npz of benchmarks/row_mean_baseline.py [fitted on a synthetic drive]")
    ap.add_argument("--constant-depth", type=float, default=None,
                    help="constant baseline depth in metres [the synthetic drive's median depth]")
    ap.add_argument("--synth", type=Path, default=None,
                    help="an undemon-synth raw root to fit the baselines on [rendered now: undemon-synth SYNTH "
                         + " ".join(SYNTH_ARGS) + "]")
    return ap.parse_args(argv)


def check_inputs(args: argparse.Namespace, out: Path) -> None:
    """One-line errors for bad paths and values, before any work."""
    if not (args.data / "object_training").is_dir():
        raise BadInputError(f"{args.data}: no object_training/ folder (the real_kitti layout)")
    for name in ("row_mean", "synth"):
        path = getattr(args, name)
        if path is not None and not path.exists():
            raise BadInputError(f"{path}: not found (--{name.replace('_', '-')})")
    if args.constant_depth is not None and not MIN_DEPTH < args.constant_depth < MAX_DEPTH:
        raise BadInputError(f"--constant-depth {args.constant_depth}: outside {MIN_DEPTH}..{MAX_DEPTH} m")
    if out.exists():
        raise OutputError(f"{out}: exists; a run never writes into an earlier run's folder")


def predict_all(model, frames: Sequence[Frame]) -> tuple[list[np.ndarray], float]:  # Model
    """The model's depth maps (metres, NaN = none) of the frames at each frame's camera, and the seconds."""
    t0 = time.perf_counter()
    preds = [model.depth(str(f.image_path), f.camera).depth_m for f in frames]
    return preds, time.perf_counter() - t0


def per_frame_breakdowns(frames: Sequence[Frame], preds: Sequence[np.ndarray]) -> dict:
    """Each frame's own breakdown (no scaling) and its summed relative error."""
    out = {}
    for f, p in zip(frames, preds):
        parts = breakdown([f], [p])
        parts["total_abs_rel_sum"] = region_metrics([f.gt], [p], [valid_mask(f.gt)])["abs_rel_sum"]
        out[f.name] = parts
    return out


def measure(args: argparse.Namespace, work: Path) -> dict:
    """Run the model and the baselines on every part of the data folder; every figure in one dict."""
    from undemon.runtime.api import Model
    from undemon.runtime.bundle import default_model_dir

    t0 = time.perf_counter()
    model = Model.load(args.model, backend=args.backend, precision=args.precision,
                       mirror_average=args.mirror_average)
    res: dict = {"seconds": {"model_load": time.perf_counter() - t0}, "backend": model.describe()}
    frames = load_object_frames(args.data / "object_training")
    preds, res["seconds"]["object_frames"] = predict_all(model, frames)
    t1 = time.perf_counter()
    row, const, res["baselines"] = fit_baselines(args.row_mean, args.constant_depth, args.synth, work)
    res["seconds"]["baselines_fit"] = time.perf_counter() - t1
    methods = {"model": preds, **baseline_maps(frames, row, const)}
    res["frames"], res["preds"] = frames, preds
    res["object"] = {m: score_method(frames, p) for m, p in methods.items()}
    res["object_per_frame_breakdown"] = per_frame_breakdowns(frames, preds)
    if (args.data / "stereo2012").is_dir():
        pair, fx, baseline = load_stereo(args.data / "stereo2012")
        spreds, res["seconds"]["stereo_pair"] = predict_all(model, pair)
        base = baseline_maps(pair, row, const)
        res["stereo_frames"], res["stereo_preds"] = pair, spreds
        res["stereo"] = score_stereo(pair, {"model": spreds, **base})
        res["stereo_camera"] = {"fx_px": fx, "baseline_m": baseline, **view_alignment(pair[0].bgr, pair[1].bgr)}
    if (args.data / "odometry_grey_0x").is_dir():
        folder = args.model or default_model_dir()
        pose_model = model
        if args.precision == "int8" and not (folder / INT8_FILES["pose"]).is_file():
            pose_model = Model.load(args.model, backend=args.backend, precision="fp32",
                                    mirror_average=args.mirror_average)
            res["pose_precision_note"] = f"no {INT8_FILES['pose']}: the drive's pose network runs fp32"
        res["drive"] = run_drive(pose_model, args.data / "odometry_grey_0x")
        res["backend"] = "\n".join(dict.fromkeys((model.describe() + "\n" + pose_model.describe()).splitlines()))
        res["seconds"]["grey_drive"] = res["drive"]["seconds"]
    res["seconds"]["total"] = time.perf_counter() - t0
    return res


def report(args: argparse.Namespace, res: dict, command: str, stamp: str) -> list[str]:
    """The run's text (printed, kept in run-*.txt, and summary.md's body)."""
    frames = res["frames"]
    b = res["baselines"]
    lines = [f"# Real streets: {args.model or 'the bundled model'} on real KITTI data ({stamp})", "",
             f"command: {command}", "(REAL_KITTI = the real_kitti data folder: KITTI object training frames "
             f"{frames[0].name}-{frames[-1].name}, KITTI stereo 2012 pair 000070, a 51-frame KITTI odometry grey drive)",
             f"machine: {cpu_model_name()} (lscpu model name)", f"networks: {res['backend']}".replace("\n", "; "),
             f"precision asked: {args.precision}, backend asked: {args.backend}"
             + (", the depth network's maps mirror-averaged" if args.mirror_average else "")
             + (f" ({res['pose_precision_note']})" if "pose_precision_note" in res else ""),
             "seconds: " + ", ".join(f"{k} {v:.1f}" for k, v in res["seconds"].items()),
             f"baselines: row mean = {b['row_mean']}; constant = {b['constant_m']:.2f} m ({b['constant']})"
             + (f"; synthetic drive: {b['synth_render']}" if "synth_render" in b else ""), "",
             f"## LiDAR frames: KITTI object training frames {frames[0].name}-{frames[-1].name}", "",
             "Each frame's own calibration (P2 R0_rect Tr_velo_to_cam, devkit -1 px), Garg crop, 1e-3..80 m. "
             "'Abs Rel .. d1': the mean over frames (undemon-eval depth --split object's protocol); 'pooled': "
             "every scored pixel of the nine frames together; median-scaled: each frame scaled by "
             "median(gt) / median(pred). median gt/pred: over the pooled pixels (> 1: the prediction is too near).",
             "", *headline_lines(res["object"]), "### Per frame (model, no scaling unless named)", "",
             *per_frame_lines(frames, res["object"], res["object_per_frame_breakdown"]),
             "### Where the error is (pooled pixels of the nine frames, no scaling)", "",
             f"share of error = the region's summed |pred - gt| / gt over the nine frames' sum. {THIN_RULE}. "
             f"{CONTENT_RULE}. Horizon: the frame's principal point row (P2 cy).", "", *breakdown_lines(res["object"])]
    if "stereo" in res:
        cam = res["stereo_camera"]
        lines += ["## Stereo pair: KITTI stereo 2012 pair 000070", "",
                  f"disp_occ as depth fx B / d (fx {cam['fx_px']:.3f} px, B {cam['baseline_m']:.4f} m of P0 / P1), the "
                  "model at P0's intrinsics; colour = colored_0, grey = image_0 read as one channel and fed as three "
                  "equal channels (undemon.preprocess.to_rgb); the two views line up best at a shift of "
                  f"{cam['colour_vs_grey_best_shift_px']:.0f} px (grey-level correlation "
                  f"{cam['colour_vs_grey_best_ncc']:.4f}; {cam['colour_vs_grey_ncc_at_0px']:.4f} at 0 px), so both "
                  "are scored against the same ground truth. 'every pixel': every ground-truth pixel under 80 m; "
                  "no scaling.", "", *stereo_lines(res["stereo"])]
    if "drive" in res:
        d = res["drive"]
        cam = d["camera"] or {}
        lines += ["## Grey drive: 51 frames of a KITTI odometry sequence (00-02 calibration group)", "",
                  f"Model.odometry on image_0/ (the pose network takes no intrinsics: the camera of calib_P0_P1.txt, "
                  f"fx {cam.get('fx', float('nan')):.3f} cx {cam.get('cx', float('nan')):.4f} "
                  f"cy {cam.get('cy', float('nan')):.4f} px, is not an input; frames resized to the network's size as "
                  f"undemon-infer odometry does), {d['seconds']:.1f} s; ground-truth path "
                  f"{path_length(d['gt']):.2f} m ({d['mean_step_m']:.3f} m a frame). evaluate_trajectory, snippet 3, "
                  "no scale alignment.", "", *drive_lines(d)]
    return lines


def write_outputs(out: Path, res: dict, lines: list[str], stamp: str) -> None:
    """Figures, summary.md, figures.json and the raw run-*.txt into ``out`` (every file atomically)."""
    for f, p in zip(res["frames"], res["preds"]):
        write_png(out / f"frame_{f.name}.png", frame_figure(f, p, f"KITTI object training frame {f.name}: image"))
    for f, p in zip(res.get("stereo_frames", []), res.get("stereo_preds", [])):
        write_png(out / f"stereo_{f.name}.png", frame_figure(f, p, f"KITTI stereo 2012 pair 000070, {f.name}: image"))
    if "drive" in res:
        write_png(out / "drive_trajectory.png", drive_figure(res["drive"]))
    keep = {k: v for k, v in res.items() if k not in ("frames", "preds", "stereo_frames", "stereo_preds", "drive")}
    if "drive" in res:
        keep["drive"] = {k: v for k, v in res["drive"].items() if k not in ("poses", "gt")}
        keep["drive"]["pred_positions_m"] = res["drive"]["poses"]["model"][:, :3, 3].tolist()
    keep["rules"] = {"thin": THIN_RULE, "content": CONTENT_RULE, "ranges_m": RANGES_M,
                     "min_depth_m": MIN_DEPTH, "max_depth_m": MAX_DEPTH, "crop": "garg"}
    atomic_write_text(out / "figures.json", json.dumps(jsonable(keep), indent=1, allow_nan=True) + "\n")
    atomic_write_text(out / "summary.md", "\n".join(lines) + "\n")
    atomic_write_text(out / f"run-{stamp}.txt", "\n".join(LINES) + "\n")


def run(args: argparse.Namespace, argv: Sequence[str]) -> Path:
    """Measure and write one new output folder (built beside it, renamed into place at the end)."""
    now = dt.datetime.now()
    stamp = now.strftime("%Y-%m-%d-%H%M")
    out = args.out or Path(__file__).resolve().parent / f"real-streets-{stamp}"
    check_inputs(args, out)
    shown = [("REAL_KITTI" if a == str(args.data) else a) for a in argv]
    command = "python benchmarks/real_streets.py " + shlex.join(shown)
    LINES.clear()
    out.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix=".real-streets-", dir=out.parent) as tmp:
        work, staged = Path(tmp) / "work", Path(tmp) / "out"
        work.mkdir()
        staged.mkdir()
        res = measure(args, work)
        lines = report(args, res, command, stamp)
        for line in lines + [f"output folder: {out.name}/ (frame_*.png, stereo_*.png, drive_trajectory.png, "
                             f"summary.md, figures.json, run-{stamp}.txt)"]:
            say(line)
        write_outputs(staged, res, lines, stamp)
        if out.exists():
            raise OutputError(f"{out}: appeared during the run; this run's outputs are not written")
        staged.rename(out)
    return out


def main(argv: Sequence[str] | None = None) -> int:
    """The command; returns the exit code (errors as one line on stderr)."""
    argv = list(sys.argv[1:] if argv is None else argv)
    args = parse_args(argv)
    try:
        out = run(args, argv)
    except UndemonError as exc:
        print(f"error: {first_line(exc)}", file=sys.stderr)
        return exc.exit_code
    return 0 if out.is_dir() else 3


if __name__ == "__main__":
    sys.exit(main())
