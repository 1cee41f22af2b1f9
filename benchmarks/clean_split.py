"""Drop the frames where the synthetic camera sits inside an object from a split list.

Usage: python benchmarks/clean_split.py SYNTH_ROOT SPLIT_IN SPLIT_OUT [--radius 2] [--min-median 1.0]

The generator of 2026-12-15 (first version of the rich presets) sometimes drives the camera
through a roadside obstacle: for a few frames the whole view is that object's surface at
~0.05 m (4% of the frames of ``undemon-synth --seed 0``). This writes SPLIT_OUT with every
entry whose frame, or a frame within --radius of it (a snippet reaches its neighbours), has a
median ground-truth depth below --min-median metres removed, and prints how many it removed.
The raw drive ``DATE_drive_NNNN_sync`` is the odometry sequence ``NN`` of the same folder.
"""

from __future__ import annotations

import argparse
import re
from pathlib import Path

import cv2
import numpy as np


def bad_frames(root: Path, min_median: float) -> set[tuple[int, int]]:
    bad = set()
    for f in sorted(root.glob("sequences/*/depth_2/*.png")):
        d = cv2.imread(str(f), cv2.IMREAD_UNCHANGED).astype(np.float32) / 256.0
        v = d[d > 0]
        if v.size == 0 or float(np.median(v)) < min_median:
            bad.add((int(f.parent.parent.name), int(f.stem)))
    return bad


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("root", type=Path)
    ap.add_argument("split_in", type=Path)
    ap.add_argument("split_out", type=Path)
    ap.add_argument("--radius", type=int, default=2)
    ap.add_argument("--min-median", type=float, default=1.0)
    args = ap.parse_args()
    bad = bad_frames(args.root, args.min_median)
    kept, dropped = [], 0
    for line in args.split_in.read_text().splitlines():
        parts = line.split()
        drive = int(re.search(r"drive_(\d+)_sync", parts[0]).group(1))
        frame = int(parts[1])
        if any((drive, frame + k) in bad for k in range(-args.radius, args.radius + 1)):
            dropped += 1
        else:
            kept.append(line)
    args.split_out.write_text("\n".join(kept) + "\n")
    print(f"{args.split_in}: {len(bad)} frames inside an object; dropped {dropped} of {dropped + len(kept)} entries "
          f"-> {args.split_out}")


if __name__ == "__main__":
    main()
