"""Held-out accuracy of a model on every backend x precision: depth and pose metrics.

    python benchmarks/backend_accuracy.py HELDOUT_ROOT [--model DIR] [--json OUT.json]

HELDOUT_ROOT is the bundled model's held-out set, as ``models/build_default.sh`` makes it:
``undemon-synth ROOT --layout both --preset heldout --sequences 3 --frames 150 --height 128
--width 256 --seed 0`` (drives none of the training drives shares a random stream with). Depth:
every frame of ``ROOT/eval_frames.txt`` (``models/eval_default.sh`` writes it: 450 frames)
against the exact rendered depth (``--gt-source png``, Garg crop, 1e-3..80 m, no median
scaling); poses: every drive ``ROOT/sequences/NN`` (3-frame snippets, metric), the metrics
averaged over the drives. The same protocol and library calls as ``undemon-eval depth`` /
``pose --seq-dir`` with ``--model``, once per backend x precision. A precision whose file a
network lacks (int8 without ``<kind>_int8.onnx``) gets no row for that network.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

from undemon.eval.depth_data import disparity_to_depth, raw_depth_samples
from undemon.eval.depth_metrics import evaluate_depth_map, mean_depth_metrics
from undemon.eval.pose_metrics import evaluate_trajectory
from undemon.formats import read_kitti_poses, read_split
from undemon.model_format import INT8_FILES
from undemon.runtime.backends import openvino_available
from undemon.runtime.bundle import ModelBundle, default_model_dir
from undemon.runtime.depth import DepthEstimator
from undemon.runtime.image import read_image
from undemon.runtime.motion import PoseNetSource
from undemon.runtime.odometry import chain_trajectory

COMBOS = [("onnxruntime", "fp32"), ("onnxruntime", "int8"), ("openvino", "fp32"), ("openvino", "bf16"),
          ("openvino", "int8")]
POSE_KEYS = ("ate_snippet_m", "t_err_pct", "r_err_deg_per_100m")


def depth_metrics(root: Path, model: Path | None, backend: str, precision: str) -> dict:
    est = DepthEstimator(ModelBundle.load(model, need=("disp",), backend=backend, precision=precision))
    per = []
    for s in raw_depth_samples(root, list(read_split(root / "eval_frames.txt")), "png", 1):
        s.baseline = float(est.metadata.baseline_m)
        pred, _ = disparity_to_depth(est.disparity_fraction(read_image(s.image)), s)
        per.append(evaluate_depth_map(s.gt_depth, pred, 1e-3, 80.0, "garg", False, name=s.name))
    return mean_depth_metrics(per, 80.0)


def pose_metrics(root: Path, model: Path | None, backend: str, precision: str) -> dict:
    """Trajectory metrics of every drive of ``root``, averaged (keys of ``POSE_KEYS`` that exist)."""
    source = PoseNetSource(ModelBundle.load(model, need=("pose",), backend=backend, precision=precision))
    per = []
    for seq in sorted(p for p in (root / "sequences").iterdir() if p.is_dir()):
        frames = (read_image(p) for p in sorted((seq / "image_2").glob("*.png")))
        pred = np.stack(list(chain_trajectory(source, frames)))
        per.append(evaluate_trajectory(read_kitti_poses(root / "poses" / f"{seq.name}.txt"), pred, snippet=3))
    return {k: float(np.mean([m[k] for m in per])) for k in POSE_KEYS if all(isinstance(m.get(k), float) for m in per)}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("root", type=Path)
    ap.add_argument("--model", type=Path, default=None, help="model folder [the bundled model]")
    ap.add_argument("--json", type=Path, default=None)
    args = ap.parse_args()
    folder = args.model or default_model_dir()
    has_int8 = {kind: (folder / name).is_file() for kind, name in INT8_FILES.items()}
    drives = len([p for p in (args.root / "sequences").iterdir() if p.is_dir()])
    frames = len(list(read_split(args.root / "eval_frames.txt")))
    rows = []
    print(f"{'backend':12s} {'precision':9s} {'Abs Rel':>8s} {'Sq Rel':>7s} {'RMSE':>6s} {'d<1.25':>7s} "
          f"{'ATE snip m':>10s} {'t_err %':>8s} {'r_err':>7s}  (depth: {frames} frames, Garg, 80 m; poses: mean of "
          f"{drives} drives; r_err in deg/100 m)")
    for backend, precision in COMBOS:
        if backend == "openvino" and not openvino_available():
            continue
        t0 = time.perf_counter()
        d = depth_metrics(args.root, args.model, backend, precision) if precision != "int8" or has_int8["disp"] else {}
        p = pose_metrics(args.root, args.model, backend, precision) if precision != "int8" or has_int8["pose"] else {}
        rows.append({"backend": backend, "precision": precision, "depth": d, "pose": p,
                     "seconds": time.perf_counter() - t0})
        depth_cols = (f"{d['abs_rel']:8.4f} {d['sq_rel']:7.4f} {d['rmse']:6.3f} {d['d1']:7.4f}" if d
                      else f"{'-':>8s} {'-':>7s} {'-':>6s} {'-':>7s}")
        r_err = p.get("r_err_deg_per_100m", float("nan")) if p else float("nan")
        pose_cols = (f"{p['ate_snippet_m']:10.4f} {p['t_err_pct']:8.2f} {r_err:7.2f}" if p
                     else f"{'-':>10s} {'-':>8s} {'-':>7s}")
        print(f"{backend:12s} {precision:9s} {depth_cols} {pose_cols}")
    ref = rows[0]
    print("relative to onnxruntime fp32 (Abs Rel / snippet ATE / t_err): " + "; ".join(
        f"{r['backend']} {r['precision']} "
        + (f"{100 * (r['depth']['abs_rel'] / ref['depth']['abs_rel'] - 1):+.2f}%" if r["depth"] else "-") + " / "
        + (f"{100 * (r['pose']['ate_snippet_m'] / ref['pose']['ate_snippet_m'] - 1):+.2f}% / "
           f"{100 * (r['pose']['t_err_pct'] / ref['pose']['t_err_pct'] - 1):+.2f}%" if r["pose"] else "- / -")
        for r in rows))
    if args.json is not None:
        args.json.write_text(json.dumps(rows, indent=2) + "\n", encoding="utf-8")
    return 0


if __name__ == "__main__":
    sys.exit(main())
