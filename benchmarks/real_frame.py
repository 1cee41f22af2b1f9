"""Sim-to-real check: a model's metric depth on a real KITTI frame against its LiDAR scan.

Reads one frame in KITTI's 3D-object layout (``ROOT/image_2/ID.png``, ``ROOT/velodyne/ID.bin``,
``ROOT/calib/ID.txt``), projects the scan into the left colour camera (P2 R0_rect Tr_velo_to_cam,
the devkit's -1 pixel offset, nearest point per pixel), runs the model at KITTI's own intrinsics
(the frame's P2) and scores it the Eigen way: Garg crop, 1e-3 to 80 m, no median scaling. Beside
the model it scores two baselines that know nothing of the image: the image row alone (rank
correlation of depth with the row) and a training set's mean depth per row (``--row-mean``, the
``.npz`` of ``benchmarks/row_mean_baseline.py``, resized to the frame). It also gives the LiDAR
pixels nearer than 10 m (the parked cars of a residential street) their own median ratio, and
splits the pixels at the horizon (the principal point's row): above it are the trees, facades and
poles, below it the road and the cars.

Usage:
    python benchmarks/real_frame.py ROOT ID --model DIR --out OUT_PREFIX [--row-mean TRAIN.npz]
Writes OUT_PREFIX.txt (the figures), OUT_PREFIX.json and OUT_PREFIX.png (image | LiDAR |
prediction, one inverse-depth colour scale).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import cv2
import numpy as np

from undemon.atomic import atomic_path
from undemon.camera import Camera
from undemon.eval.depth_metrics import compute_depth_metrics, garg_crop_mask
from undemon.eval.velodyne_gt import velodyne_to_depth_map
from undemon.formats import read_object_calib, read_velodyne
from undemon.runtime.api import Model

MIN_DEPTH, MAX_DEPTH, NEAR_M = 1e-3, 80.0, 10.0


def spearman(a: np.ndarray, b: np.ndarray) -> float:
    """Rank correlation of two 1-D arrays (ties broken by order; enough for continuous values)."""
    ra, rb = np.argsort(np.argsort(a)), np.argsort(np.argsort(b))
    return float(np.corrcoef(ra, rb)[0, 1])


def colour(inv_depth: np.ndarray, lo: float, hi: float) -> np.ndarray:
    """BGR magma view of inverse depth in [lo, hi] 1/m."""
    x = np.clip((inv_depth - lo) / (hi - lo), 0, 1)
    return cv2.applyColorMap((x * 255).astype(np.uint8), cv2.COLORMAP_MAGMA)


def _region(g: np.ndarray, p: np.ndarray) -> dict[str, float | int]:
    """Pixel count, LiDAR median (m), median ratio model / LiDAR and Abs Rel of one set of pixels."""
    if g.size == 0:
        return {"pixels": 0, "lidar_median_m": float("nan"), "median_ratio": float("nan"), "abs_rel": float("nan")}
    return {"pixels": int(g.size), "lidar_median_m": float(np.median(g)), "median_ratio": float(np.median(p / g)),
            "abs_rel": float(np.mean(np.abs(p - g) / g))}


def load_frame(root: Path, frame_id: str) -> tuple[Path, np.ndarray, np.ndarray, Camera]:
    """One frame of a KITTI 3D-object folder: its image path, the image (BGR uint8 [H, W, 3]), the
    projected LiDAR depth ([H, W] float32 metres, 0 = no point) and the camera of its P2."""
    image_path = root / "image_2" / f"{frame_id}.png"
    bgr = cv2.imread(str(image_path), cv2.IMREAD_COLOR)
    h, w = bgr.shape[:2]
    calib = read_object_calib(root / "calib" / f"{frame_id}.txt")
    points = read_velodyne(root / "velodyne" / f"{frame_id}.bin")
    gt = velodyne_to_depth_map(points, calib["P2"], calib["R0_rect"], calib["Tr_velo_to_cam"], h, w)
    P2 = calib["P2"]
    return image_path, bgr, gt, Camera(P2[0, 0], P2[1, 1], P2[0, 2], P2[1, 2], w, h, source="the frame's P2")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("root", type=Path)
    parser.add_argument("frame_id")
    parser.add_argument("--model", type=Path, default=None, help="model folder [the bundled model]")
    parser.add_argument("--out", type=Path, required=True)
    parser.add_argument("--row-mean", type=Path, default=None)
    parser.add_argument("--mirror-average", action="store_true",
                        help="blend with the mirrored image's depth (undemon-infer depth --mirror-average)")
    args = parser.parse_args()

    image_path, bgr, gt, camera = load_frame(args.root, args.frame_id)
    h, w = bgr.shape[:2]

    model = Model.load(args.model, mirror_average=args.mirror_average)
    depth = model.depth(str(image_path), camera).depth_m
    pred = np.clip(np.nan_to_num(depth, nan=MAX_DEPTH), MIN_DEPTH, MAX_DEPTH)
    mask = garg_crop_mask(h, w) & (gt > MIN_DEPTH) & (gt < MAX_DEPTH)
    g, p = gt[mask].astype(np.float64), pred[mask].astype(np.float64)
    rows = np.nonzero(mask)[0].astype(np.float64)
    result = {"model": str(args.model or "bundled"), "backend": model.describe(), "mirror_average": args.mirror_average,
              "lidar_pixels": int(mask.sum()),
              "metrics": compute_depth_metrics(g, p), "spearman": spearman(g, p),
              "spearman_row_only": spearman(g, -rows),
              "pred_vs_row_correlation": float(np.corrcoef(p, rows)[0, 1])}
    near = g < NEAR_M
    result["near"] = {"pixels": int(near.sum()), "lidar_median_m": float(np.median(g[near])),
                      "pred_median_m": float(np.median(p[near])),
                      "median_ratio": float(np.median(p[near] / g[near]))}
    above = rows < camera.cy  # above the horizon of a level camera: trees, facades, poles
    result["above_horizon"] = _region(g[above], p[above])
    result["below_horizon"] = _region(g[~above], p[~above])
    if args.row_mean is not None:
        means = np.load(args.row_mean)["depth"][0].astype(np.float32)
        prior = cv2.resize(means, (w, h), interpolation=cv2.INTER_LINEAR)
        prior = np.clip(np.nan_to_num(prior, nan=MAX_DEPTH), MIN_DEPTH, MAX_DEPTH)
        result["row_mean_metrics"] = compute_depth_metrics(g, prior[mask].astype(np.float64))

    lines = [f"frame {image_path.name} ({w}x{h}), camera fx={camera.fx:.2f} px (the frame's P2), "
             f"{result['lidar_pixels']} LiDAR pixels in the Garg crop, 1e-3..80 m, no median scaling",
             f"model: {result['model']}; {result['backend']}" + ("; mirror-averaged" if args.mirror_average else ""),
             "model:    " + " ".join(f"{k} {v:.3f}" for k, v in result["metrics"].items()),
             f"rank correlation with the LiDAR: model {result['spearman']:.3f}, image row alone "
             f"{result['spearman_row_only']:.3f}; model vs row index {result['pred_vs_row_correlation']:.3f}",
             f"LiDAR pixels nearer than {NEAR_M:.0f} m: {near.sum()}, LiDAR median {result['near']['lidar_median_m']:.2f} m, "
             f"model median {result['near']['pred_median_m']:.2f} m (median ratio {result['near']['median_ratio']:.2f})"]
    for name in ("above", "below"):
        r = result[f"{name}_horizon"]
        lines.append(f"LiDAR pixels {name} the horizon (row {camera.cy:.0f}): {r['pixels']}, LiDAR median "
                     f"{r['lidar_median_m']:.2f} m, median ratio {r['median_ratio']:.2f}, abs_rel {r['abs_rel']:.3f}")
    if "row_mean_metrics" in result:
        lines.append("row mean: " + " ".join(f"{k} {v:.3f}" for k, v in result["row_mean_metrics"].items()))
    text = "\n".join(lines) + "\n"
    print(text, end="")
    args.out.parent.mkdir(parents=True, exist_ok=True)
    with atomic_path(args.out.with_suffix(".txt")) as tmp:
        tmp.write_text(text)
    with atomic_path(args.out.with_suffix(".json")) as tmp:
        tmp.write_text(json.dumps(result, indent=2) + "\n")

    lo, hi = 1.0 / MAX_DEPTH, 1.0 / 3.0
    lidar = np.zeros_like(bgr)
    has = gt > 0
    dilated = cv2.dilate(np.where(has, 1.0 / np.maximum(gt, 1e-3), 0).astype(np.float32), np.ones((3, 3)))
    lidar_view = colour(dilated, lo, hi)
    lidar[cv2.dilate(has.astype(np.uint8), np.ones((3, 3))) > 0] = lidar_view[cv2.dilate(
        has.astype(np.uint8), np.ones((3, 3))) > 0]
    panel = np.vstack([bgr, lidar, colour(1.0 / pred, lo, hi)])
    with atomic_path(args.out.with_suffix(".png")) as tmp:
        cv2.imwrite(str(tmp) + ".png", panel)
        Path(str(tmp) + ".png").replace(tmp)


if __name__ == "__main__":
    main()
