"""The trivial depth baseline: the training set's mean ground-truth depth per pixel row.

Writes ``OUT.npz`` holding ``depth`` [N, H, W] (metres), one map per line of the test split, so that
``undemon-eval depth --pred OUT.npz`` scores it with exactly the protocol used for the model.

Usage:
    python benchmarks/row_mean_baseline.py DATA_ROOT OUT.npz [--max-depth 80] [--test-root R --split S]
DATA_ROOT is an `undemon-synth` raw root (``splits/train_files.txt``, ``splits/test_files.txt`` and
``DRIVE/proj_depth/groundtruth/image_02/*.png``). ``--test-root`` / ``--split``: predict for another
folder's split list (e.g. a held-out preset) with DATA_ROOT's training means.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from undemon.atomic import atomic_path
from undemon.formats import read_depth_png, read_split


def gt_path(root: Path, folder: str, frame: int) -> Path:
    return root / folder / "proj_depth" / "groundtruth" / "image_02" / f"{frame:010d}.png"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("root", type=Path)
    parser.add_argument("out", type=Path)
    parser.add_argument("--max-depth", type=float, default=80.0)
    parser.add_argument("--test-root", type=Path, default=None)
    parser.add_argument("--split", type=Path, default=None)
    args = parser.parse_args()
    total = count = None
    for entry in read_split(args.root / "splits" / "train_files.txt"):
        depth = read_depth_png(gt_path(args.root, entry.folder, entry.frame)).astype(np.float64)
        valid = (depth > 1e-3) & (depth < args.max_depth)
        if total is None:
            total, count = np.zeros(depth.shape[0]), np.zeros(depth.shape[0])
        total += np.where(valid, depth, 0.0).sum(axis=1)
        count += valid.sum(axis=1)
    row_mean = np.where(count > 0, total / np.maximum(count, 1), args.max_depth)
    test_root = args.test_root or args.root
    test = read_split(args.split or test_root / "splits" / "test_files.txt")
    width = read_depth_png(gt_path(test_root, test[0].folder, test[0].frame)).shape[1]
    maps = np.repeat(np.tile(row_mean[:, None], (1, width))[None], len(test), axis=0).astype(np.float32)
    with atomic_path(args.out) as tmp:
        with open(tmp, "wb") as handle:
            np.savez(handle, depth=maps)
    print(f"wrote {args.out}: {len(test)} maps {maps.shape[1]}x{maps.shape[2]} (row means of "
          f"{int(count.sum())} training depths)")


if __name__ == "__main__":
    main()
