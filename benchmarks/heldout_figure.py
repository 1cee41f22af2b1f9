"""Figure of one held-out drive: image | ground-truth depth | predicted depth | Abs Rel error map.

Usage: python benchmarks/heldout_figure.py SEQ_DIR OUT.png [--model DIR] [--frames 30,75,120] [--max-depth 40]

SEQ_DIR is an odometry sequence folder of ``undemon-synth`` (``image_2/``, ``depth_2/``,
``calib.txt``). One row per frame: the left image, the exact depth and the model's metric depth
(same colour scale, 0 .. --max-depth m, turbo; black = no ground truth), and |pred - gt| / gt
(0 .. 0.5, inferno). The row's title gives that frame's Abs Rel over the valid pixels.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import cv2
import numpy as np

from undemon.atomic import atomic_path
from undemon.formats import read_depth_png
from undemon.formats.calib import camera_from_odometry_calib
from undemon.runtime import Model


def _colour(values: np.ndarray, vmax: float, cmap: int, valid: np.ndarray) -> np.ndarray:
    scaled = np.clip(np.nan_to_num(values, nan=0.0) / vmax, 0, 1)
    out = cv2.applyColorMap((scaled * 255).astype(np.uint8), cmap)
    out[~valid] = 0
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("seq", type=Path)
    ap.add_argument("out", type=Path)
    ap.add_argument("--model", type=Path, default=None)
    ap.add_argument("--frames", default="30,75,120")
    ap.add_argument("--max-depth", type=float, default=40.0)
    args = ap.parse_args()
    model = Model.load(args.model)
    rows = []
    for frame in (int(f) for f in args.frames.split(",")):
        image_path = args.seq / "image_2" / f"{frame:06d}.png"
        bgr = cv2.imread(str(image_path))
        gt = read_depth_png(args.seq / "depth_2" / f"{frame:06d}.png")
        h, w = gt.shape
        camera, _ = camera_from_odometry_calib(args.seq / "calib.txt", w, h)
        pred = model.depth(str(image_path), camera=camera).depth_m
        valid = (gt > 1e-3) & (gt < 80) & np.isfinite(pred)
        err = np.where(valid, np.abs(pred - gt) / np.maximum(gt, 1e-3), 0)
        abs_rel = float(err[valid].mean()) if valid.any() else float("nan")
        tiles = [bgr, _colour(gt, args.max_depth, cv2.COLORMAP_TURBO, gt > 0),
                 _colour(pred, args.max_depth, cv2.COLORMAP_TURBO, np.isfinite(pred)),
                 _colour(err, 0.5, cv2.COLORMAP_INFERNO, valid)]
        row = np.hstack(tiles)
        title = np.zeros((18, row.shape[1], 3), np.uint8)
        cv2.putText(title, f"{args.seq.name} frame {frame}: image | exact depth | predicted (0-{args.max_depth:g} m) | "
                    f"abs rel error (0-0.5), frame Abs Rel {abs_rel:.3f}", (4, 13), cv2.FONT_HERSHEY_SIMPLEX, 0.4,
                    (255, 255, 255), 1, cv2.LINE_AA)
        rows += [title, row]
    with atomic_path(args.out) as tmp:
        ok, data = cv2.imencode(".png", np.vstack(rows))
        Path(tmp).write_bytes(data.tobytes())
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
