"""A model's metric depth on held-out synthetic drives, split at the horizon (the principal point's row).

The same split as ``benchmarks/real_frame.py`` on the real KITTI frame: above the horizon are
the trees, facades and poles, below it the road and the cars. Scored like ``undemon-eval depth``
(ground-truth PNGs, Garg crop, 1e-3 to 80 m, no median scaling), pooled over every pixel of every
frame of the split.

Usage:
    python benchmarks/horizon_split.py DATA_ROOT SPLIT --model DIR --out OUT.json
DATA_ROOT is an ``undemon-synth`` raw root (``DATE/calib_cam_to_cam.txt``,
``DRIVE/image_02/data/*.png``, ``DRIVE/proj_depth/groundtruth/image_02/*.png``); SPLIT lists
``FOLDER FRAME l`` lines (``models/eval_default.sh`` writes ``eval_frames.txt``).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from undemon.atomic import atomic_path
from undemon.camera import Camera
from undemon.eval.depth_metrics import garg_crop_mask
from undemon.formats import camera_from_cam_to_cam, read_depth_png, read_split
from undemon.runtime.api import Model

MIN_DEPTH, MAX_DEPTH = 1e-3, 80.0


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("root", type=Path)
    parser.add_argument("split", type=Path)
    parser.add_argument("--model", type=Path, required=True)
    parser.add_argument("--out", type=Path, required=True)
    args = parser.parse_args()
    model = Model.load(args.model, backend="onnxruntime", precision="fp32")
    ratios: dict[str, list[np.ndarray]] = {"above": [], "below": []}  # predicted / true depth per pixel
    cameras: dict[tuple[Path, int, int], Camera] = {}  # one calibration file per date folder
    entries = read_split(args.split)
    for entry in entries:
        drive = args.root / entry.folder
        gt = read_depth_png(drive / "proj_depth" / "groundtruth" / "image_02" / f"{entry.frame:010d}.png")
        h, w = gt.shape
        key = (drive.parent, w, h)
        if key not in cameras:
            cameras[key] = camera_from_cam_to_cam(drive.parent / "calib_cam_to_cam.txt", w, h)[0]
        camera = cameras[key]
        depth = model.depth(str(drive / "image_02" / "data" / f"{entry.frame:010d}.png"), camera).depth_m
        pred = np.clip(np.nan_to_num(depth, nan=MAX_DEPTH), MIN_DEPTH, MAX_DEPTH)
        mask = garg_crop_mask(h, w) & (gt > MIN_DEPTH) & (gt < MAX_DEPTH)
        rows = np.arange(h)[:, None].repeat(w, axis=1)
        for name, region in (("above", mask & (rows < camera.cy)), ("below", mask & (rows >= camera.cy))):
            ratios[name].append(pred[region].astype(np.float64) / gt[region].astype(np.float64))
    result = {"model": str(args.model), "frames": len(entries)}
    pooled = {name: np.concatenate(r) if r else np.zeros(0) for name, r in ratios.items()}
    total = sum(r.size for r in pooled.values())
    for name, r in pooled.items():  # |p - g| / g = |p / g - 1|
        result[f"{name}_horizon"] = {"pixels": int(r.size), "share": float(r.size / max(total, 1)),
                                     "abs_rel": float(np.mean(np.abs(r - 1.0))) if r.size else float("nan"),
                                     "median_ratio": float(np.median(r)) if r.size else float("nan")}
    text = "".join(f"{args.root.name} ({len(entries)} frames), pixels {name} the horizon: "
                   f"{r['pixels']} ({r['share']:.0%}), abs_rel {r['abs_rel']:.3f}, median ratio {r['median_ratio']:.2f}\n"
                   for name in ("above", "below") for r in [result[f"{name}_horizon"]])
    print(text, end="")
    with atomic_path(args.out) as tmp:
        tmp.write_text(json.dumps(result, indent=2) + "\n")


if __name__ == "__main__":
    main()
