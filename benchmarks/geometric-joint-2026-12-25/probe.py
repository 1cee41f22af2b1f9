"""Probe: each geometric odometry step refined jointly with the corners' depths, the depth network's
disparity a prior of finite trust instead of a fixed truth.

The runtime (runtime/geometric.py) lifts each tracked corner with the depth network's depth and
solves the step by PnP, so every depth error goes into the motion, and corners beyond 60 m (or
under 1.33 px of disparity) are left out although the far field fixes the rotation best. Here the
step starts from PnP's and is then refined over the motion and every corner's inverse depth:
residuals are the reprojection in frame t+1 (pixels, Huber) and, per corner, its disparity against
the network's (pixels of the tracking image) divided by sigma = A + B x disparity; the far corners
join with their weak prior. Scale still comes from the priors alone (metric, nothing fitted).
The runs replace ``geometric.solve_step`` for their duration; nothing of the product is changed.

Usage: python probe.py DATA_DIR [--variants pnp,joint:1:0.1,...,runtime] [--sets heldout,...]
(DATA_DIR holds heldout/, heldout-wide/, heldout-close/ in the odometry layout; variant
joint:A:B is sigma = A px + B x disparity; rotation:A:B joint:A:B's rotation with the translation
solved again from the prior depths; pnp: PnP's step alone, runtime: the package's step as it is)
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

import undemon.runtime as ud
from undemon.eval.pose_eval import PoseSequence, evaluate_poses
from undemon.formats import read_kitti_poses
from undemon.runtime import geometric
from undemon.runtime.depth_prior_step import refine_with_depth_priors
from undemon.runtime.geometric import StepResult, translation_given_rotation

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # benchmarks/, for probe_modules
from probe_modules import probe_beside


PNP_SOLVE = geometric.solve_step
#: the essential-matrix probe beside this one: its PnP-only step and its sweep over the held-out drives
ROTATION_PROBE = probe_beside("geometric-rotation-2026-12-24")
HUBER_PX = 1.0
ITERATIONS = 8


def joint_solver(a_px: float, b_rel: float):
    """A ``solve_step`` replacement: PnP's step, then ``refine_with_depth_priors`` (the runtime's, written
    from this probe's first version) over PnP's inliers and the far
    corners that PnP's motion reprojects within the inlier threshold."""

    def solve(p0, p1, z, K, settings, ransac_px, baseline_m) -> StepResult:
        step = PNP_SOLVE(p0, p1, z, K, settings, ransac_px, baseline_m)
        if step.T is None:
            return step
        fb = K[0, 0] * baseline_m                                     # px m: disparity = fb / depth
        with np.errstate(invalid="ignore", divide="ignore"):
            ok = np.isfinite(z) & (z > settings.min_depth_m)
        rays = np.stack([(p0[:, 0] - K[0, 2]) / K[0, 0], (p0[:, 1] - K[1, 2]) / K[1, 1], np.ones(len(p0))], 1)
        obs = np.stack([(p1[:, 0] - K[0, 2]) / K[0, 0], (p1[:, 1] - K[1, 2]) / K[1, 1]], 1)
        rho0 = np.where(ok, 1.0 / np.where(ok, z, 1.0), 0.0)
        R, t = step.T[:3, :3], step.T[:3, 3]
        q = rays @ R.T + rho0[:, None] * t
        err = np.linalg.norm((q[:, :2] / np.maximum(q[:, 2:], 1e-6) - obs) * K[[0, 1], [0, 1]], axis=1)
        use = ok & (err < ransac_px)
        if use.sum() < settings.min_inliers:
            return step
        sigma = (a_px + b_rel * fb * rho0[use]) / fb                  # 1/m
        T = refine_with_depth_priors(step.T, p0[use].astype(np.float64), p1[use].astype(np.float64), rho0[use], K,
                                     sigma, HUBER_PX, ITERATIONS)
        return StepResult(T, int(use.sum())) if np.isfinite(T).all() else step

    return solve


def rotation_only_solver(a_px: float, b_rel: float):
    """``joint_solver``'s rotation, the translation solved again with it from the corners' prior depths
    (``translation_given_rotation``, disparity-weighted as the runtime's PnP step), over the same corners."""
    joint = joint_solver(a_px, b_rel)

    def solve(p0, p1, z, K, settings, ransac_px, baseline_m) -> StepResult:
        step = joint(p0, p1, z, K, settings, ransac_px, baseline_m)
        if step.T is None:
            return step
        far = min(settings.max_depth_m, K[0, 0] * baseline_m / settings.min_disparity_px)
        with np.errstate(invalid="ignore"):
            ok = np.isfinite(z) & (z > settings.min_depth_m) & (z < far)
        zs = z[ok].astype(np.float64)
        obj = np.stack([(p0[ok, 0] - K[0, 2]) / K[0, 0] * zs, (p0[ok, 1] - K[1, 2]) / K[1, 1] * zs, zs], axis=1)
        img = p1[ok].astype(np.float64)
        R = step.T[:3, :3]
        seen = (obj @ R.T + step.T[:3, 3])
        err = np.linalg.norm(seen[:, :2] / seen[:, 2:] * K[[0, 1], [0, 1]] + K[[0, 1], [2, 2]] - img, axis=1)
        near = err < 2 * ransac_px
        if near.sum() < settings.min_inliers:
            return step
        T = step.T.copy()
        T[:3, 3] = translation_given_rotation(obj[near], img[near], K, R, settings.disparity_weight)
        return StepResult(T, step.inliers) if np.isfinite(T).all() else step

    return solve


def run(model: ud.Model, seq: Path, gt: Path, variant: str) -> dict:
    if variant == "pnp":
        geometric.solve_step = ROTATION_PROBE.pnp_only
    elif variant != "runtime":  # runtime: geometric.solve_step as the package has it
        kind, a, b = variant.split(":")
        solver = (joint_solver if kind == "joint" else rotation_only_solver)(float(a), float(b))
        geometric.solve_step = lambda *args, width_px=None: solver(*args[:7])
    try:
        poses = model.odometry(seq, method="geometric").poses
    finally:
        geometric.solve_step = PNP_SOLVE
    G = read_kitti_poses(gt)
    return evaluate_poses([PoseSequence(seq.name, G, poses)], snippet=3).per_sequence[seq.name]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("data", type=Path)
    ap.add_argument("--variants", default="pnp,joint:1:0.1")
    ap.add_argument("--sets", default="heldout,heldout-wide,heldout-close")
    args = ap.parse_args()
    model = ud.Model.load()
    print(f"model: {model.describe()}", flush=True)
    ROTATION_PROBE.sweep(model, args.data, args.sets, args.variants, run, name_width=14)


if __name__ == "__main__":
    main()
