"""Where the bundled DispNet reads depth too near: median log(true / predicted) by column, row and depth band.

Runs the model the way ``undemon-eval depth`` does (Garg crop, 1e-3..80 m) on a split of a synthetic
raw-layout root with ground-truth PNGs, and prints the median ratio true / predicted for every
column band (8 across the crop), row band (4 down) and true-depth band (a ratio > 1: read too near),
and the median and mean disparity error in pixels (predicted - true, at the image's width) by the
true disparity.

    python bias_probe.py ROOT SPLIT [--model DIR] [--every N] [--precision auto|fp32|int8]
"""
from __future__ import annotations

import argparse
import math
from pathlib import Path

import numpy as np

from undemon.eval.depth_data import disparity_to_depth, raw_depth_samples, read_depth_split
from undemon.runtime.bundle import ModelBundle
from undemon.runtime.depth import DepthEstimator


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("root", type=Path)
    ap.add_argument("split", type=Path)
    ap.add_argument("--model", type=Path, default=None)
    ap.add_argument("--every", type=int, default=1, help="every Nth split entry")
    ap.add_argument("--precision", default="auto", help="the runtime's: auto (int8 where the folder has it), fp32, int8")
    a = ap.parse_args()
    _, entries = read_depth_split(a.split)
    entries = entries[::a.every]
    est = DepthEstimator(ModelBundle.load(a.model, need=("disp",), precision=a.precision))
    cols, rows, gts, logr, dpx = [], [], [], [], []
    for s in raw_depth_samples(a.root, entries, "png"):
        disp = est.file_disparity_fraction(s.image)
        pred, _ = disparity_to_depth(disp, s)
        h, w = s.gt_depth.shape
        y0, y1, x0, x1 = int(0.40810811 * h), int(0.99189189 * h), int(0.03594771 * w), int(0.96405229 * w)
        g = s.gt_depth[y0:y1, x0:x1]
        p = np.clip(pred[y0:y1, x0:x1], 1e-3, 80.0)
        m = (g > 1e-3) & (g < 80.0) & np.isfinite(p)
        yy, xx = np.nonzero(m)
        cols.append((xx + x0) / w)
        rows.append((yy + y0) / h)
        gts.append(g[m])
        logr.append(np.log(g[m] / p[m]))
        dpx.append(s.fx * s.baseline * (1.0 / p[m] - 1.0 / g[m]))  # predicted - true disparity, pixels
    col, row, gt, lr, err_px = (np.concatenate(v) for v in (cols, rows, gts, logr, dpx))
    print(f"{len(entries)} images, {lr.size} pixels; overall median true/pred {math.exp(np.median(lr)):.4f}, "
          f"mean log ratio {np.mean(lr):+.4f}")
    def table(name: str, key: np.ndarray, edges: list[float]) -> None:
        print(f"\nby {name}:")
        for lo, hi in zip(edges[:-1], edges[1:]):
            sel = (key >= lo) & (key < hi)
            if sel.sum() == 0:
                continue
            r = lr[sel]
            print(f"  {lo:6.2f}-{hi:6.2f}  n {sel.sum():8d}  median true/pred {math.exp(np.median(r)):.4f}  "
                  f"share read >25% near {np.mean(r > math.log(1.25)):.3f}  >25% far {np.mean(r < -math.log(1.25)):.3f}")
    table("column (fraction of width)", col, list(np.linspace(0.0, 1.0, 9)))
    table("row (fraction of height)", row, [0.40, 0.55, 0.70, 0.85, 1.0])
    table("true depth (m)", gt, [0, 5, 10, 15, 20, 30, 50, 80])
    true_px = s.fx * s.baseline / gt
    print(f"\nby true disparity (pixels at {s.width} wide; fx {s.fx:.1f} px, baseline {s.baseline:.3f} m):")
    for lo, hi in [(0.5, 1), (1, 1.5), (1.5, 2), (2, 3), (3, 4), (4, 6), (6, 10), (10, 20), (20, 60)]:
        sel = (true_px >= lo) & (true_px < hi)
        if sel.sum():
            print(f"  {lo:5.1f}-{hi:5.1f} px  n {sel.sum():8d}  predicted - true: median {np.median(err_px[sel]):+.3f} px, "
                  f"mean {np.mean(err_px[sel]):+.3f} px")


if __name__ == "__main__":
    main()
