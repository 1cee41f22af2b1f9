"""A probe: does a disparity calibration fitted on synthetic training drives lift the far field?

The depth network reads the far field too near (a disparity offset of +0.3..+0.9 px at 2-10 px,
``benchmarks/training.md`` sections 17-20). This fits, on frames of *training* drives with exact
depth, the median true disparity in each bin of predicted disparity (pixels at the image's width),
made non-decreasing, identity beyond the table (and, per bin, the mean of true over predicted
depth), and then runs any of the project's own scoring
commands with the model's disparities passed through it (``DepthEstimator.run_network`` wrapped),
so that the corrected and the plain model are scored by the same code.

    python probe.py fit ROOT SPLIT OUT.json [--model DIR] [--every N]
    python probe.py run CAL.json SCRIPT [ARGS...]    # SCRIPT: a .py file or a console script name
"""
from __future__ import annotations

import argparse
import json
import runpy
import sys
from importlib.metadata import entry_points
from pathlib import Path

import numpy as np

from undemon.eval.depth_data import raw_depth_samples, read_depth_split
from undemon.runtime.bundle import ModelBundle
from undemon.runtime.depth import DepthEstimator
from undemon.runtime.image import resize

EDGES_PX = np.r_[np.arange(0.5, 8.0, 0.25), np.arange(8.0, 16.01, 0.5)]  # predicted disparity bins (px)
MIN_PIXELS = 2000


def fit(root: Path, split: Path, model: Path | None, every: int) -> dict:
    """The calibration table (fractions of width) from ``root``'s frames in ``split``."""
    _, entries = read_depth_split(split)
    est = DepthEstimator(ModelBundle.load(model, need=("disp",), precision="fp32"))
    preds, trues, frames = [], [], 0
    for s in raw_depth_samples(root, entries[::every], "png"):
        h, w = s.gt_depth.shape
        disp = resize(est.file_disparity_fraction(s.image), w, h) * w  # px at the image's width
        ok = np.isfinite(s.gt_depth) & (s.gt_depth > 1e-3) & (s.gt_depth < 200.0)
        trues.append(s.fx * s.baseline / s.gt_depth[ok])
        preds.append(disp[ok])
        frames += 1
    p, t, width = np.concatenate(preds), np.concatenate(trues), w
    centre, median, counts, depth_ratio = [], [], [], []
    for lo, hi in zip(EDGES_PX[:-1], EDGES_PX[1:]):
        sel = (p >= lo) & (p < hi)
        if sel.sum() >= MIN_PIXELS:
            centre.append(float(np.median(p[sel])))
            median.append(float(np.median(t[sel])))
            counts.append(int(sel.sum()))
            depth_ratio.append(float(np.mean(p[sel] / t[sel])))  # mean true depth / predicted depth
    corrected = np.maximum.accumulate(np.minimum(median, centre[-1]))  # non-decreasing, at most the last bin
    table = {"predicted_px": [0.0, *centre, float(EDGES_PX[-1])], "corrected_px": [0.0, *corrected.tolist(),
                                                                                     float(EDGES_PX[-1])]}
    return {"frames": frames, "width_px": width, "pixels_per_bin": counts, "mean_depth_ratio": depth_ratio, **table,
            "predicted": [v / width for v in table["predicted_px"]],
            "corrected": [v / width for v in table["corrected_px"]]}


def install(cal: dict) -> None:
    """Wrap ``DepthEstimator.run_network``: disparities (fraction of width) through the table."""
    xp, fp = np.asarray(cal["predicted"]), np.asarray(cal["corrected"])
    plain = DepthEstimator.run_network

    def calibrated(self: DepthEstimator, x: np.ndarray) -> np.ndarray:
        d = plain(self, x)
        return np.where(d < xp[-1], np.interp(d, xp, fp), d).astype(np.float32)

    DepthEstimator.run_network = calibrated


def run(cal_path: Path, script: str, args: list[str]) -> None:
    install(json.loads(cal_path.read_text()))
    sys.argv = [script, *args]
    if script.endswith(".py"):
        runpy.run_path(script, run_name="__main__")
        return
    (ep,) = [e for e in entry_points(group="console_scripts") if e.name == script]
    sys.exit(ep.load()())


def main() -> None:
    if len(sys.argv) > 1 and sys.argv[1] == "run":
        run(Path(sys.argv[2]), sys.argv[3], sys.argv[4:])
        return
    ap = argparse.ArgumentParser()
    ap.add_argument("mode", choices=["fit"])
    ap.add_argument("root", type=Path)
    ap.add_argument("split", type=Path)
    ap.add_argument("out", type=Path)
    ap.add_argument("--model", type=Path, default=None)
    ap.add_argument("--every", type=int, default=10)
    a = ap.parse_args()
    cal = fit(a.root, a.split, a.model, a.every)
    a.out.write_text(json.dumps(cal, indent=1) + "\n")
    for p, c, n, r in zip(cal["predicted_px"][1:-1], cal["corrected_px"][1:-1], cal["pixels_per_bin"],
                          cal["mean_depth_ratio"]):
        print(f"predicted {p:6.2f} px -> {c:6.2f} px  ({c - p:+.2f}; {n} px); mean true / predicted depth {r:.3f}")
    print(f"{cal['frames']} frames at {cal['width_px']} px wide")


if __name__ == "__main__":
    main()
