"""What the synthetic drives show: pixel shares of sky, road, cars and foliage, and how often parked
cars stand 3-10 m away on both sides of the image (from the exact depth and object classes).

Usage: python benchmarks/synth_scene_stats.py [--drives 8] [--frames 60] [--every 10] [--preset train]

Renders the left view only (no images written) of ``--drives`` drives of seed 0 at 128x256 and
prints one line per quantity. It runs against whatever ``undemon.data.synth`` is importable, so
with ``PYTHONPATH`` set to a ``git archive`` of an older commit it measures the older generator
(classes it lacks count as absent).
"""

from __future__ import annotations

import argparse

import numpy as np

from undemon.data.synth import make_sequence
from undemon.data.synth import scene as scene_mod
from undemon.data.synth.render import render_view


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--drives", type=int, default=8)
    ap.add_argument("--frames", type=int, default=60)
    ap.add_argument("--every", type=int, default=10)
    ap.add_argument("--preset", default="train")
    args = ap.parse_args()
    cars = [getattr(scene_mod, n) for n in ("CAR", "CABIN", "WHEEL") if hasattr(scene_mod, n)]
    leaves = [getattr(scene_mod, n) for n in ("CROWN", "TRUNK", "HEDGE") if hasattr(scene_mod, n)]
    stats: dict[str, list[float]] = {k: [] for k in ("sky", "road", "car", "foliage", "both_sides", "car_depth")}
    for d in range(args.drives):
        seq = make_sequence(0, d, args.frames, 128, 256, preset=args.preset, photos=False)
        for i in range(0, args.frames, args.every):
            hits = render_view(seq.scene, seq.trajectory.poses[i], seq.camera)[1]
            kind, depth = hits.kind, hits.depth
            car = np.isin(kind, cars)
            stats["sky"].append(float(np.isinf(depth).mean()))
            stats["road"].append(float((kind == scene_mod.GROUND).mean()))
            stats["car"].append(float(car.mean()))
            stats["foliage"].append(float(np.isin(kind, leaves).mean()))
            near = car & (depth > 3.0) & (depth < 10.0)
            stats["both_sides"].append(float(near[:, :85].sum() > 20 and near[:, -85:].sum() > 20))
            if car.any():
                stats["car_depth"].append(float(np.median(depth[car])))
    n = len(stats["sky"])
    print(f"preset {args.preset}: {args.drives} drives x {args.frames // args.every} frames (left view, 256x128)")
    for key in ("sky", "road", "car", "foliage"):
        print(f"  {key} pixel share: mean {np.mean(stats[key]):.3f}")
    print(f"  frames with car pixels 3-10 m away in both outer thirds: {np.mean(stats['both_sides']):.2f} of {n}")
    print(f"  median depth of car pixels (frames with cars): {np.median(stats['car_depth']):.1f} m")


if __name__ == "__main__":
    main()
