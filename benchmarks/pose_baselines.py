"""The trivial pose baselines of a drive: standing still, and driving straight at a constant speed.

Usage: python benchmarks/pose_baselines.py GT_POSES OUT_DIR [--speed M_PER_FRAME | --speed-from TRAIN_ROOT]

Writes OUT_DIR/zero_motion.txt (every pose the identity) and OUT_DIR/constant_speed.txt (straight
ahead, +z, at one step a frame: --speed, or the median step of every drive under
TRAIN_ROOT/poses/), KITTI pose files with as many frames as GT_POSES, so that
``undemon-eval pose --gt GT_POSES --pred FILE`` scores them with the model's protocol.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from undemon.formats import read_kitti_poses, write_kitti_poses


def training_median_step(root: Path) -> float:
    steps = [np.linalg.norm(np.diff(read_kitti_poses(p)[:, :3, 3], axis=0), axis=1)
             for p in sorted((root / "poses").glob("*.txt"))]
    return float(np.median(np.concatenate(steps)))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("gt", type=Path)
    ap.add_argument("out", type=Path)
    ap.add_argument("--speed", type=float, default=None)
    ap.add_argument("--speed-from", type=Path, default=None)
    args = ap.parse_args()
    n = len(read_kitti_poses(args.gt))
    speed = args.speed if args.speed is not None else training_median_step(args.speed_from)
    args.out.mkdir(parents=True, exist_ok=True)
    still = np.repeat(np.eye(4)[None], n, axis=0)
    write_kitti_poses(args.out / "zero_motion.txt", still)
    straight = still.copy()
    straight[:, 2, 3] = speed * np.arange(n)
    write_kitti_poses(args.out / "constant_speed.txt", straight)
    print(f"wrote {args.out}/zero_motion.txt and constant_speed.txt ({n} frames, {speed:.3f} m a frame)")


if __name__ == "__main__":
    main()
