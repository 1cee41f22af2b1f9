"""The turn of a trajectory against its ground truth: total yaw (degrees, about the camera's y axis,
summed over the steps), mean per-step yaw error, and the path length ratio.

Usage: python heading.py PRED_KITTI_POSES GT_KITTI_POSES
"""

from __future__ import annotations

import sys

import numpy as np

from undemon.formats import read_kitti_poses


def step_yaw_deg(poses: np.ndarray) -> np.ndarray:
    """[N-1] yaw of each step T_i^-1 T_{i+1} (degrees)."""
    rel = np.linalg.inv(poses[:-1]) @ poses[1:]
    return np.degrees(np.arctan2(rel[:, 0, 2], rel[:, 2, 2]))


def main() -> None:
    pred, gt = read_kitti_poses(sys.argv[1]), read_kitti_poses(sys.argv[2])
    yp, yg = step_yaw_deg(pred), step_yaw_deg(gt)
    length = lambda p: float(np.linalg.norm(np.diff(p[:, :3, 3], axis=0), axis=1).sum())  # noqa: E731
    print(f"total yaw: prediction {yp.sum():.2f} deg, ground truth {yg.sum():.2f} deg; "
          f"mean step yaw error {np.mean(yp - yg):+.3f} deg; path length ratio {length(pred) / length(gt):.3f}")


if __name__ == "__main__":
    main()
