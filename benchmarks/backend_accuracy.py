"""Held-out accuracy of a model on every backend x precision (issue 12): depth and pose metrics.

    python benchmarks/backend_accuracy.py SYNTH_ROOT [--render] [--model DIR] [--json OUT.json]

SYNTH_ROOT is ``undemon-synth SYNTH_ROOT --layout both --sequences 10 --frames 160 --height 128
--width 256 --seed 0`` (the bundled model's data, models/README.md), or, with ``--render``, only
its drive 9 rendered here (the generator's own writer; the same bytes, as each drive depends only
on the seed and its index); the held-out drive is drive 9:
depth on ``SYNTH_ROOT/splits/test_files.txt`` against the exact rendered depth (``--gt-source png``,
Garg crop, 1e-3..80 m, no median scaling), poses over ``SYNTH_ROOT/sequences/09`` (3-frame
snippets, metric). Same protocol and library calls as ``undemon-eval depth`` / ``pose --seq-dir``
with ``--model``, once per backend x precision.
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
from undemon.runtime.backends import openvino_available
from undemon.runtime.bundle import ModelBundle
from undemon.runtime.depth import DepthEstimator
from undemon.runtime.image import read_image
from undemon.runtime.motion import PoseNetSource
from undemon.runtime.odometry import chain_trajectory

COMBOS = [("onnxruntime", "fp32"), ("onnxruntime", "int8"), ("openvino", "fp32"), ("openvino", "bf16"),
          ("openvino", "int8")]


def depth_metrics(root: Path, model: Path | None, backend: str, precision: str) -> dict:
    est = DepthEstimator(ModelBundle.load(model, need=("disp",), backend=backend, precision=precision))
    per = []
    for s in raw_depth_samples(root, list(read_split(root / "splits" / "test_files.txt")), "png", 1):
        s.baseline = float(est.metadata.baseline_m)
        pred, _ = disparity_to_depth(est.disparity_fraction(read_image(s.image)), s)
        per.append(evaluate_depth_map(s.gt_depth, pred, 1e-3, 80.0, "garg", False, name=s.name))
    return mean_depth_metrics(per, 80.0)


def pose_metrics(root: Path, model: Path | None, backend: str, precision: str) -> dict:
    seq = root / "sequences" / "09"
    source = PoseNetSource(ModelBundle.load(model, need=("pose",), backend=backend, precision=precision))
    frames = (read_image(p) for p in sorted((seq / "image_2").glob("*.png")))
    pred = np.stack(list(chain_trajectory(source, frames)))
    m = evaluate_trajectory(read_kitti_poses(root / "poses" / "09.txt"), pred, snippet=3)
    return {k: v for k, v in m.items() if isinstance(v, float)}


def render_drive_9(root: Path) -> None:
    """Drive 9 of ``undemon-synth --sequences 10 --frames 160 --height 128 --width 256 --seed 0``."""
    from undemon.data.synth.rig import cam_to_cam_calib
    from undemon.data.synth.sequence import make_sequence
    from undemon.data.synth.writer import _CALIB_TIME, DATE, _Writer
    from undemon.formats.calib import write_cam_to_cam, write_velo_to_cam

    writer = _Writer(root, "both")
    seq = make_sequence(0, 9, 160, 128, 256)
    writer.calibration(seq)
    # the date's calibration files (the generator writes them with drive 0; the rig is the same)
    write_cam_to_cam(root / DATE / "calib_cam_to_cam.txt", cam_to_cam_calib(seq.camera, seq.baseline_m), _CALIB_TIME)
    write_velo_to_cam(root / DATE / "calib_velo_to_cam.txt", seq.velo_to_cam, _CALIB_TIME)
    for i in range(160):
        writer.frame(seq, i)
    writer.trajectory(seq)
    writer.splits(10, 160)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("root", type=Path)
    ap.add_argument("--render", action="store_true", help="render drive 9 into ROOT first")
    ap.add_argument("--model", type=Path, default=None)
    ap.add_argument("--json", type=Path, default=None)
    args = ap.parse_args()
    if args.render:
        render_drive_9(args.root)
    rows = []
    print(f"{'backend':12s} {'precision':9s} {'Abs Rel':>8s} {'Sq Rel':>7s} {'RMSE':>6s} {'d<1.25':>7s} "
          f"{'ATE snip m':>10s} {'t_err %':>8s}  (depth: 160 images of drive 9, Garg, 80 m; pose: drive 9)")
    for backend, precision in COMBOS:
        if backend == "openvino" and not openvino_available():
            continue
        t0 = time.perf_counter()
        d = depth_metrics(args.root, args.model, backend, precision)
        # the pose network has no int8 file: its int8 rows would repeat fp32, so none is run
        p = pose_metrics(args.root, args.model, backend, precision) if precision != "int8" else {}
        rows.append({"backend": backend, "precision": precision, "depth": d, "pose": p,
                     "seconds": time.perf_counter() - t0})
        ate = f"{p['ate_snippet_m']:10.4f} {p['t_err_pct']:8.2f}" if p else f"{'-':>10s} {'-':>8s}"
        print(f"{backend:12s} {precision:9s} {d['abs_rel']:8.4f} {d['sq_rel']:7.4f} {d['rmse']:6.3f} "
              f"{d['d1']:7.4f} {ate}")
    ref = rows[0]["depth"]["abs_rel"]
    print("Abs Rel relative to onnxruntime fp32: " + ", ".join(
        f"{r['backend']} {r['precision']} {100 * (r['depth']['abs_rel'] / ref - 1):+.2f}%" for r in rows))
    if args.json is not None:
        args.json.write_text(json.dumps(rows, indent=2) + "\n", encoding="utf-8")
    return 0


if __name__ == "__main__":
    sys.exit(main())
