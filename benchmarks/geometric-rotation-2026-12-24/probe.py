"""Probe: the rotation of each geometric step from the essential matrix (depth-free) instead of PnP.

The geometric odometry (runtime/geometric.py) solves each step by PnP on corners lifted with the
depth network's depth, then the translation again with that rotation, near points weighted more.
A depth that is biased (too near, or too far) couples into PnP's rotation; the essential matrix
of the same tracked corners gives a rotation that no depth enters. This probe runs both on the
held-out drives (undemon-synth --preset heldout / heldout-wide / heldout-close, 128x256) with the
bundled model, the essential-matrix variant by replacing the step solver for the run only, and
prints t_err, r_err, snippet ATE and path length per drive and mean per set.

Usage: python probe.py DATA_DIR [--variants pnp,essential]   (DATA_DIR holds heldout/, heldout-wide/,
heldout-close/ in the odometry layout)
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import cv2
import numpy as np

import undemon.runtime as ud
from undemon.eval.pose_eval import PoseSequence, evaluate_poses
from undemon.formats import read_kitti_poses
from undemon.runtime import geometric
from undemon.runtime.geometric import StepResult, translation_given_rotation

PNP_SOLVE = geometric.solve_step


def pnp_only(p0, p1, z, K, settings, ransac_px, baseline_m, width_px=None) -> StepResult:
    """PnP's step as the runtime had it when this probe ran, without the rotation refinement the runtime
    has since (``width_px`` ignored)."""
    return PNP_SOLVE(p0, p1, z, K, settings, ransac_px, baseline_m)


def essential_solve(p0: np.ndarray, p1: np.ndarray, z: np.ndarray, K: np.ndarray, settings, ransac_px: float,
                    baseline_m: float, width_px: int | None = None) -> StepResult:
    """PnP's step, then the rotation from the essential matrix of the same corners where it has
    enough inliers, and the translation solved again with that rotation (near points weighted)."""
    step = PNP_SOLVE(p0, p1, z, K, settings, ransac_px, baseline_m)
    if step.T is None or len(p0) < settings.min_inliers:
        return step
    E, mask = cv2.findEssentialMat(p0.astype(np.float64), p1.astype(np.float64), K, method=cv2.RANSAC,
                                   prob=0.999, threshold=ransac_px)
    if E is None or E.shape != (3, 3) or int(mask.sum()) < settings.min_inliers:
        return step
    n, R, _, _ = cv2.recoverPose(E, p0.astype(np.float64), p1.astype(np.float64), K, mask=mask.copy())
    if n < settings.min_inliers:
        return step
    far = min(settings.max_depth_m, K[0, 0] * baseline_m / settings.min_disparity_px)
    with np.errstate(invalid="ignore"):
        ok = np.isfinite(z) & (z > settings.min_depth_m) & (z < far) & (mask[:, 0] > 0)
    if ok.sum() < settings.min_inliers:
        return step
    zs = z[ok].astype(np.float64)
    obj = np.stack([(p0[ok, 0] - K[0, 2]) / K[0, 0] * zs, (p0[ok, 1] - K[1, 2]) / K[1, 1] * zs, zs], axis=1)
    T = np.eye(4)
    T[:3, :3] = R
    T[:3, 3] = translation_given_rotation(obj, p1[ok].astype(np.float64), K, R, settings.disparity_weight)
    return StepResult(T, int(ok.sum())) if np.isfinite(T).all() else step


def run(model: ud.Model, seq: Path, gt: Path, variant: str) -> dict:
    geometric.solve_step = essential_solve if variant == "essential" else pnp_only
    try:
        poses = model.odometry(seq, method="geometric").poses
    finally:
        geometric.solve_step = PNP_SOLVE
    return scored(seq, gt, poses)


def scored(seq: Path, gt: Path, poses: np.ndarray) -> dict:
    """The project's pose metrics of ``poses`` against the ground truth ``gt`` (3-frame snippets)."""
    return evaluate_poses([PoseSequence(seq.name, read_kitti_poses(gt), poses)], snippet=3).per_sequence[seq.name]


def sweep(model: ud.Model, data: Path, sets: str, variants: str, run_one=run, name_width: int = 10) -> None:
    """Print t_err, r_err, snippet ATE and path length of each variant (``run_one(model, seq, gt, variant)``)
    on each drive of each set of ``data``, and the mean per set."""
    print(f"{'set':14} {'drive':5} {'variant':{name_width}} {'t_err %':>8} {'r_err':>8} {'ATE snip':>9} {'length x':>9}")
    for set_name in sets.split(","):
        means: dict[str, list] = {}
        for seq in sorted((data / set_name / "sequences").iterdir()):
            gt = data / set_name / "poses" / f"{seq.name}.txt"
            for variant in variants.split(","):
                m = run_one(model, seq, gt, variant)
                row = (m["t_err_pct"], m["r_err_deg_per_100m"], m["ate_snippet_m"], m["length_ratio"])
                means.setdefault(variant, []).append(row)
                print(f"{set_name:14} {seq.name:5} {variant:{name_width}} {row[0]:8.2f} {row[1]:8.2f} {row[2]:9.4f} "
                      f"{row[3]:9.3f}", flush=True)
        for variant, rows in means.items():
            r = np.mean(np.array(rows), axis=0)
            print(f"{set_name:14} {'mean':5} {variant:{name_width}} {r[0]:8.2f} {r[1]:8.2f} {r[2]:9.4f} {r[3]:9.3f}",
                  flush=True)
    sys.stdout.flush()


def sweep_main(description: str, variants: str, run_one=run, name_width: int = 10) -> None:
    """A probe's command line (DATA_DIR, --variants, --sets): ``sweep`` with the bundled model."""
    ap = argparse.ArgumentParser(description=description)
    ap.add_argument("data", type=Path)
    ap.add_argument("--variants", default=variants)
    ap.add_argument("--sets", default="heldout,heldout-wide,heldout-close")
    args = ap.parse_args()
    model = ud.Model.load()
    print(f"model: {model.describe()}", flush=True)
    sweep(model, args.data, args.sets, args.variants, run_one, name_width)


def main() -> None:
    sweep_main(__doc__.splitlines()[0], "pnp,essential")


if __name__ == "__main__":
    main()
