"""Metric depth of the bundled sample against its exact depth (the README's sample figures).

Usage: python benchmarks/sample_accuracy.py [--model DIR] [--disp-png OUT.png]

Runs the model on ``samples/street.png`` (1242x375) with the model's training camera scaled to the
image (as ``undemon-infer depth`` does without a calibration file), compares the metric depth with
``samples/street_depth_gt.png`` (Garg crop, 1e-3..80 m, no median scaling) and prints the metrics;
``--disp-png`` writes the disparity as a colour view (the README's figure).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import cv2
import numpy as np

from undemon.eval.depth_metrics import compute_depth_metrics, garg_crop_mask
from undemon.formats import read_depth_png
from undemon.runtime import Model

SAMPLES = Path(__file__).resolve().parents[1] / "samples"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--model", type=Path, default=None)
    ap.add_argument("--disp-png", type=Path, default=None)
    args = ap.parse_args()
    model = Model.load(args.model)
    result = model.depth(str(SAMPLES / "street.png"))
    gt = read_depth_png(SAMPLES / "street_depth_gt.png")
    pred = np.nan_to_num(result.depth_m, nan=80.0)
    valid = (gt > 1e-3) & (gt < 80) & garg_crop_mask(*gt.shape)
    m = compute_depth_metrics(gt[valid], np.clip(pred[valid], 1e-3, 80))
    print(f"{model.describe()}\ncamera: {result.camera.source}")
    print("samples/street.png vs street_depth_gt.png (Garg crop, 80 m, metric): " +
          ", ".join(f"{k} {m[k]:.3f}" for k in ("abs_rel", "sq_rel", "rmse", "rmse_log", "d1", "d2", "d3")))
    if args.disp_png is not None:
        d = result.disparity_px
        view = cv2.applyColorMap((np.clip(d / np.nanpercentile(d, 99), 0, 1) * 255).astype(np.uint8),
                                 cv2.COLORMAP_MAGMA)
        cv2.imwrite(str(args.disp_png), view)
        print(f"wrote {args.disp_png}")


if __name__ == "__main__":
    main()
