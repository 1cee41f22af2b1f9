"""Direction of each odometry step's translation, against the ground truth's, on held-out drives.

For each drive and variant (a set of ``undemon-infer odometry`` flags): the model's odometry (the
real CLI), then per frame-to-frame step the heading of its translation in the step's first camera,
atan2(t_x, t_z) in degrees (positive: to the right), fitted as heading_pred = a heading_true + c
(c: degrees of sideways slip a step that is not there), beside the yaw fit of the rotation,
yaw_pred = a yaw_true + b. A slip of c degrees bends no path but moves the whole drive off at c
degrees; a yaw offset b turns it by b degrees a frame.

    python heading_probe.py --model models/default --set heldout=/work/data4/heldout:00,01,02 --variant plain=
"""

from __future__ import annotations

import argparse
import json
import subprocess
import tempfile
from pathlib import Path

import numpy as np

from undemon.formats.poses import read_kitti_poses


def steps(poses: np.ndarray) -> np.ndarray:
    """[N-1, 4, 4] frame-to-frame motions of [N, 4, 4] camera poses."""
    return np.einsum("nij,njk->nik", np.linalg.inv(poses[:-1]), poses[1:])


def headings(rel: np.ndarray) -> np.ndarray:
    """Degrees: direction of each step's translation in its first camera (x right, z forward)."""
    return np.degrees(np.arctan2(rel[:, 0, 3], rel[:, 2, 3]))


def yaws(rel: np.ndarray) -> np.ndarray:
    """Degrees: each step's rotation about the camera's y axis."""
    return np.degrees(np.arctan2(rel[:, 0, 2], rel[:, 2, 2]))


def line(true: np.ndarray, pred: np.ndarray) -> tuple[float, float]:
    """Least-squares (slope, offset) of pred = slope true + offset."""
    a, b = np.linalg.lstsq(np.stack([true, np.ones_like(true)], 1), pred, rcond=None)[0]
    return float(a), float(b)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--model", required=True)
    parser.add_argument("--set", action="append", required=True, help="NAME=ROOT:DRIVES (KITTI odometry root)")
    parser.add_argument("--variant", action="append", required=True,
                        help="NAME=FLAGS, the flags space-separated (plain=: none)")
    parser.add_argument("--json", default=None)
    args = parser.parse_args()
    rows = []
    print(f"model {args.model}; per drive: heading_pred = a heading_true + c, yaw_pred = a yaw_true + b "
          f"(degrees a step)")
    print("variant          set          drive  heading a       c   yaw a        b  mean |t| pred / true m")
    for variant in args.variant:
        vname, flags = variant.split("=", 1)
        for spec in args.set:
            sname, rest = spec.split("=", 1)
            root, drives = rest.rsplit(":", 1)
            for drive in drives.split(","):
                with tempfile.TemporaryDirectory() as tmp:
                    out = Path(tmp) / "odometry"
                    subprocess.run(["undemon-infer", "odometry", str(Path(root) / "sequences" / drive), "--out",
                                    str(out), "--model", args.model, "--save", "npy", *flags.split()],
                                   capture_output=True, text=True, check=True)
                    pred = steps(read_kitti_poses(out / "poses_kitti.txt"))
                true = steps(read_kitti_poses(Path(root) / "poses" / f"{drive}.txt"))
                moving = np.linalg.norm(true[:, :3, 3], axis=1) > 0.05  # headings of standing steps are noise
                ha, hc = line(headings(true)[moving], headings(pred)[moving])
                ya, yb = line(yaws(true), yaws(pred))
                speed_p, speed_t = (float(np.linalg.norm(r[:, :3, 3], axis=1).mean()) for r in (pred, true))
                rows.append({"variant": vname, "set": sname, "drive": drive, "heading_a": ha, "heading_c_deg": hc,
                             "yaw_a": ya, "yaw_b_deg": yb, "step_m_pred": speed_p, "step_m_true": speed_t})
                print(f"{vname:16} {sname:12} {drive:>5}  {ha:9.3f} {hc:+7.3f}  {ya:6.3f}  {yb:+7.4f}"
                      f"  {speed_p:8.3f} / {speed_t:.3f}")
        mine = [r for r in rows if r["variant"] == vname]
        print(f"{vname:16} {'all':12} {'mean':>5}  {np.mean([r['heading_a'] for r in mine]):9.3f} "
              f"{np.mean([r['heading_c_deg'] for r in mine]):+7.3f}  {np.mean([r['yaw_a'] for r in mine]):6.3f}  "
              f"{np.mean([r['yaw_b_deg'] for r in mine]):+7.4f}   (c < 0 on {sum(r['heading_c_deg'] < 0 for r in mine)}"
              f" of {len(mine)} drives)")
    if args.json:
        Path(args.json).write_text(json.dumps(rows, indent=1) + "\n", encoding="utf-8")


if __name__ == "__main__":
    main()
