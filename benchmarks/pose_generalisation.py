"""How a model's per-frame steps follow the truth on drives it trained on and on drives it never saw.

For each named set of drives (KITTI raw drive folders of an ``undemon-synth`` root with their
``poses/NN.txt``), runs the model's odometry (onnxruntime, fp32) and pools every step (frame i to
i+1, metres) of the set: the least-squares line predicted = slope x true + intercept (slope 1 and
intercept 0 = follows every speed), the step correlation, the path length ratio, and the ratio of
predicted to true distance in bins of the true step. A model that learned the motion gives the same
line on both kinds of drive; a model that memorised its training drives gives slope ~1 on them
and a flatter line (slow steps too long, fast ones too short) on new ones.

Usage:
    python benchmarks/pose_generalisation.py --model DIR --set NAME=ROOT:NN,NN,... [--set ...] --out OUT.json
ROOT is a raw root (``ROOT/2000_01_01/2000_01_01_drive_00NN_sync``, ``ROOT/poses/NN.txt``) or an
odometry root (``ROOT/sequences/NN``, ``ROOT/poses/NN.txt``).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from undemon.atomic import atomic_path
from undemon.eval.kitti_devkit import step_lengths
from undemon.eval.pose_metrics import length_correlation
from undemon.formats.poses import read_kitti_poses
from undemon.runtime.api import Model

#: Upper edges of the true-step bins, metres a frame (10 Hz: 0.05 m = 0.5 m/s; 1.3 m = 13 m/s).
BIN_EDGES = (0.0, 0.05, 0.5, 1.0, 1.3, 3.0)


def drive_folder(root: Path, number: str) -> Path:
    """The image folder of drive ``number`` (two digits) of a raw or an odometry root."""
    raw = sorted(root.glob(f"*/*_drive_00{number}_sync/image_02/data"))
    if raw:
        return raw[0]
    odometry = root / "sequences" / number / "image_2"
    if odometry.is_dir():
        return odometry
    raise SystemExit(f"error: {root}: no drive {number} (raw DATE/DATE_drive_00{number}_sync or sequences/{number})")


def step_summary(true: np.ndarray, pred: np.ndarray) -> dict[str, object]:
    """The line, correlation, length ratio and binned ratios of pooled [K] true and predicted steps (m)."""
    slope, intercept = np.polyfit(true, pred, 1)
    bins = []
    for low, high in zip(BIN_EDGES[:-1], BIN_EDGES[1:]):
        inside = (true >= low) & (true < high)
        if inside.any():
            bins.append({"true_m": [low, high], "steps": int(inside.sum()),
                         "ratio": float(pred[inside].sum() / max(true[inside].sum(), 1e-9))})
    return {"steps": int(true.size), "slope": float(slope), "intercept_m": float(intercept),
            "step_corr": length_correlation(true, pred), "length_ratio": float(pred.sum() / true.sum()),
            "bins": bins}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--model", type=Path, required=True)
    parser.add_argument("--set", dest="sets", action="append", required=True, metavar="NAME=ROOT:NN,NN")
    parser.add_argument("--out", type=Path, required=True)
    args = parser.parse_args()
    model = Model.load(args.model, backend="onnxruntime", precision="fp32")
    report: dict[str, object] = {"model": str(args.model), "sets": {}}
    for spec in args.sets:
        name, _, rest = spec.partition("=")
        root_text, _, numbers = rest.rpartition(":")
        root = Path(root_text)
        true_steps, pred_steps, drives = [], [], {}
        for number in numbers.split(","):
            truth = step_lengths(read_kitti_poses(root / "poses" / f"{number}.txt"))
            pred = step_lengths(model.odometry(drive_folder(root, number)).poses)
            if pred.shape != truth.shape:
                raise SystemExit(f"error: drive {number}: {pred.size} predicted steps, {truth.size} true")
            drives[number] = {"step_corr": length_correlation(truth, pred),
                              "length_ratio": float(pred.sum() / truth.sum())}
            true_steps.append(truth)
            pred_steps.append(pred)
        summary = step_summary(np.concatenate(true_steps), np.concatenate(pred_steps))
        report["sets"][name] = {"root": str(root), "drives": drives, **summary}
        bins = "  ".join(f"[{b['true_m'][0]:g},{b['true_m'][1]:g}) m: {b['ratio']:.2f} ({b['steps']})"
                         for b in summary["bins"])
        print(f"{name:10s} {len(drives):2d} drives, {summary['steps']} steps: pred = {summary['slope']:.3f} x true "
              f"{summary['intercept_m']:+.3f} m, step r {summary['step_corr']:.3f}, length x "
              f"{summary['length_ratio']:.3f}; pred / true by true step: {bins}")
    with atomic_path(args.out) as tmp:
        Path(tmp).write_text(json.dumps(report, indent=2) + "\n")
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
