"""Yaw bias of a model's odometry on held-out drives, optionally with the frames shifted sideways.

For each drive: the model's odometry (``undemon-infer odometry``, the real CLI), then the yaw of every
frame-to-frame step (rotation about the camera's y axis, degrees) against the ground truth's, fitted
as yaw_pred = a yaw_true + b (b: degrees a frame of turn that is not there), the summed yaw of the
drive, and the drive's t_err (``undemon-eval pose``). ``--shift DX`` moves every frame DX pixels
right (bilinear, edges repeated) before the odometry: +2.26 px at 256 wide puts a principal point
of cx = 125.24 on the image centre, where a PoseNet trained with the centre flip has its two
cameras' mean.

    python yaw_probe.py --model models/default --data /work/data4/heldout --drives 00,01,02 --shift 0 --shift 2.26
"""

from __future__ import annotations

import argparse
import json
import shutil
import subprocess
import tempfile
from pathlib import Path

import cv2
import numpy as np

from undemon.formats.poses import read_kitti_poses


def step_yaws(poses: np.ndarray) -> np.ndarray:
    """Yaw (degrees, about the camera's y axis) of each step between consecutive [N, 4, 4] poses."""
    rel = np.einsum("nij,njk->nik", np.linalg.inv(poses[:-1]), poses[1:])
    return np.degrees(np.arctan2(rel[:, 0, 2], rel[:, 2, 2]))


def shifted_copy(src: Path, dst: Path, dx: float) -> None:
    """The KITTI sequence folder ``src`` (image_2, calib.txt, times.txt) with its frames moved dx px right."""
    (dst / "image_2").mkdir(parents=True)
    for name in ("calib.txt", "times.txt"):
        shutil.copy(src / name, dst / name)
    M = np.float32([[1, 0, dx], [0, 1, 0]])
    for path in sorted((src / "image_2").iterdir()):
        image = cv2.imread(str(path))
        h, w = image.shape[:2]
        out = cv2.warpAffine(image, M, (w, h), flags=cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)
        cv2.imwrite(str(dst / "image_2" / path.name), out)


def pose_metrics(gt: Path, pred: Path, json_path: Path) -> dict:
    """The drive's metrics as ``undemon-eval pose --json`` writes them (t_err_pct, ate_snippet_m, ...)."""
    subprocess.run(["undemon-eval", "pose", "--gt", str(gt), "--pred", str(pred), "--snippet", "3",
                    "--json", str(json_path)], capture_output=True, text=True, check=True)
    return json.loads(json_path.read_text(encoding="utf-8"))


def _mean(values: list) -> float | None:
    """Mean of the values that are not None (t_err is None on a drive too short for its segments)."""
    kept = [v for v in values if v is not None]
    return float(np.mean(kept)) if kept else None


def _num(value: float | None, width: int, digits: int) -> str:
    return f"{value:{width}.{digits}f}" if value is not None else f"{'n/a':>{width}}"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--model", required=True)
    parser.add_argument("--data", required=True, help="KITTI odometry root: sequences/NN, poses/NN.txt")
    parser.add_argument("--drives", default="00,01,02")
    parser.add_argument("--shift", type=float, action="append", default=None, help="pixels right [0]")
    parser.add_argument("--json", default=None)
    args = parser.parse_args()
    data = Path(args.data)
    rows = []
    print(f"model {args.model}; yaw_pred = a yaw_true + b per drive (degrees a frame)")
    print("shift px  drive      a        b   yaw sum pred / true   t_err %  ATE snip m")
    for dx in args.shift or [0.0]:
        for drive in args.drives.split(","):
            with tempfile.TemporaryDirectory() as tmp:
                seq = data / "sequences" / drive
                if dx:
                    seq = Path(tmp) / "seq"
                    shifted_copy(data / "sequences" / drive, seq, dx)
                out = Path(tmp) / "odometry"
                subprocess.run(["undemon-infer", "odometry", str(seq), "--out", str(out), "--model", args.model,
                                "--save", "npy"], capture_output=True, text=True, check=True)
                gt_file = data / "poses" / f"{drive}.txt"
                true = step_yaws(read_kitti_poses(gt_file))
                pred = step_yaws(read_kitti_poses(out / "poses_kitti.txt"))
                a, b = np.linalg.lstsq(np.stack([true, np.ones_like(true)], 1), pred, rcond=None)[0]
                metrics = pose_metrics(gt_file, out / "poses_kitti.txt", Path(tmp) / "pose.json")
                err, ate = metrics["t_err_pct"], metrics["ate_snippet_m"]
            rows.append({"shift_px": dx, "drive": drive, "a": float(a), "b_deg": float(b),
                         "yaw_sum_pred_deg": float(pred.sum()), "yaw_sum_true_deg": float(true.sum()), "t_err": err,
                         "ate_snippet_m": ate})
            print(f"{dx:8.2f}  {drive:>5}  {a:6.3f}  {b:+7.4f}  {pred.sum():8.1f} / {true.sum():6.1f}   {_num(err, 7, 2)}  {ate:10.4f}")
        mine = [r for r in rows if r["shift_px"] == dx]
        print(f"{dx:8.2f}   mean  {np.mean([r['a'] for r in mine]):6.3f}  {np.mean([r['b_deg'] for r in mine]):+7.4f}"
              f"  {'':19}   {_num(_mean([r['t_err'] for r in mine]), 7, 2)}  {np.mean([r['ate_snippet_m'] for r in mine]):10.4f}"
              f"   (t_err over the {sum(r['t_err'] is not None for r in mine)} drives that have it)")
    if args.json:
        Path(args.json).write_text(json.dumps(rows, indent=1) + "\n", encoding="utf-8")


if __name__ == "__main__":
    main()
