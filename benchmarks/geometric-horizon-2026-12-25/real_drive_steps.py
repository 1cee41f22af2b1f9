"""Diagnosis: each step of a drive measured by the geometric step, against the ground truth.

For each pair of frames: the tracked corners, PnP's inliers, the median depth of the corners (m),
and for PnP's step alone and for the runtime's step (the rotation refined with the depths), the
step's length over the truth's, the angle between its translation and the truth's (degrees) and its
yaw (degrees); then the median and mean of the runtime step's length ratio. The depth network runs
on every frame as ``undemon-infer odometry`` runs it (the bundled model, the runtime's precision).

    python real_drive_steps.py IMAGE_DIR POSES.txt --fx 718.856 --cx 607.1928 --cy 185.2157 [--above-axis-weight W]
"""

from __future__ import annotations

import argparse
from dataclasses import replace
from pathlib import Path

import cv2
import numpy as np

from undemon.camera import Camera
from undemon.formats import read_kitti_poses
from undemon.runtime.bundle import ModelBundle
from undemon.runtime.depth import DepthEstimator
from undemon.runtime.geometric import (GeometricSettings, _shrunk, sample_depth, solve_step, track_corners,
                                       tracking_factor)


def _yaw_deg(R: np.ndarray) -> float:
    return float(np.degrees(np.arctan2(R[0, 2], R[2, 2])))


def _describe(T: np.ndarray, truth: np.ndarray) -> tuple[float, float, float]:
    """(length ratio, direction error deg, yaw deg) of step T against the true step."""
    t, g = T[:3, 3], truth[:3, 3]
    cos = float(t @ g / np.linalg.norm(t) / np.linalg.norm(g))
    return float(np.linalg.norm(t) / np.linalg.norm(g)), float(np.degrees(np.arccos(np.clip(cos, -1, 1)))), _yaw_deg(T[:3, :3])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("images", type=Path)
    ap.add_argument("poses", type=Path)
    ap.add_argument("--fx", type=float, required=True)
    ap.add_argument("--cx", type=float, required=True)
    ap.add_argument("--cy", type=float, required=True)
    ap.add_argument("--above-axis-weight", type=float, default=GeometricSettings().above_axis_weight)
    args = ap.parse_args()
    frames = [cv2.imread(str(f), cv2.IMREAD_GRAYSCALE) for f in sorted(args.images.glob("*.png"))]
    G = read_kitti_poses(args.poses)
    depth = DepthEstimator(ModelBundle.load(None, need=("disp",)))
    h, w = frames[0].shape
    cam = Camera(fx=args.fx, fy=args.fx, cx=args.cx, cy=args.cy, width=w, height=h)
    s = replace(GeometricSettings(), above_axis_weight=args.above_axis_weight)
    f, K, base = tracking_factor(w, s), cam.matrix, depth.metadata.baseline_m
    print(f"settings: above_axis_weight {s.above_axis_weight}; model: {depth.model.path.name}")
    print(" k tracks inliers median_z_m | pnp: len dir_deg yaw_deg | runtime: len dir_deg yaw_deg | truth yaw_deg")
    ratios = []
    for k in range(1, len(frames)):
        p0, p1 = track_corners(_shrunk(frames[k - 1], f), _shrunk(frames[k], f), s)
        p0, p1 = (p0 + 0.5) * f - 0.5, (p1 + 0.5) * f - 0.5
        z = sample_depth(depth.disparity_fraction(np.dstack([frames[k - 1]] * 3)), p0, cam, base)
        pnp = solve_step(p0, p1, z, K, s, s.ransac_px * f, base)
        step = solve_step(p0, p1, z, K, s, s.ransac_px * f, base, w)
        truth = np.linalg.inv(G[k]) @ G[k - 1]  # T_{k-1->k}
        a, b = _describe(pnp.T, truth), _describe(step.T, truth)
        ratios.append(b[0])
        print(f"{k:2d} {len(p0):4d} {pnp.inliers:4d} {np.nanmedian(z):6.1f} | {a[0]:5.2f} {a[1]:5.1f} {a[2]:6.2f} | "
              f"{b[0]:5.2f} {b[1]:5.1f} {b[2]:6.2f} | {_yaw_deg(truth[:3, :3]):6.2f}")
    print(f"runtime step length / truth: median {np.median(ratios):.3f}, mean {np.mean(ratios):.3f}")


if __name__ == "__main__":
    main()
