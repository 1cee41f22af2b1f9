"""Each step of a trajectory against the truth, from two KITTI poses files: the step's length ratio,
its direction error (degrees) and its yaw beside the truth's (degrees), as the horizon probe's
real_drive_steps.py prints them for its own solves; then the median and mean of the length ratios
and the steps whose direction is off by more than 10 degrees.

    python real_steps.py PRED_POSES GT_POSES
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

from undemon.formats.poses import read_kitti_poses
from undemon.runtime.transforms import invert_transform

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # benchmarks/, for probe_modules
from probe_modules import load_module

STEPS = load_module(Path(__file__).resolve().parents[1] / "geometric-horizon-2026-12-25" / "real_drive_steps.py",
                    "real_drive_steps")


def main() -> None:
    pred, gt = (read_kitti_poses(p) for p in sys.argv[1:3])
    print(" k    len dir_deg yaw_deg | truth yaw_deg")
    ratios, off = [], []
    for k in range(1, len(gt)):
        step = invert_transform(pred[k]) @ pred[k - 1]  # T_{k-1->k}
        truth = invert_transform(gt[k]) @ gt[k - 1]
        length, direction, yaw = STEPS._describe(step, truth)
        ratios.append(length)
        if direction > 10:
            off.append(k)
        print(f"{k:2d} {length:6.2f} {direction:7.1f} {yaw:7.2f} | {STEPS._yaw_deg(truth[:3, :3]):7.2f}")
    print(f"length / truth: median {np.median(ratios):.3f}, mean {np.mean(ratios):.3f}; "
          f"steps off by more than 10 degrees: {' '.join(map(str, off)) or 'none'}")


if __name__ == "__main__":
    main()
