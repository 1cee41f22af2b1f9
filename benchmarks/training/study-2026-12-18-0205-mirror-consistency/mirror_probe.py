"""How far a pose network's motions are from commuting with the mirror, on held-out drives.

For every 3-frame window (every frame of each drive as its first), the network's motion of the
window and the motion of its left-right mirror (about the training camera's principal point,
as ``--mirror-average`` mirrors), mirrored back: the mean translation difference (metres), the mean
rotation angle between them (degrees), and the mean signed differences, mirrored-back minus own,
in tx (metres) and in the rotation about the camera's y axis (degrees), which a one-sided bias
would leave away from zero.

    python mirror_probe.py --model DIR [--model DIR ...] ROOT:DRIVES [ROOT:DRIVES ...]
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import cv2
import numpy as np

from undemon.runtime.bundle import ModelBundle
from undemon.runtime.mirror import mirror_about
from undemon.runtime.motion import PoseNetSource
from undemon.runtime.transforms import invert_transform, mirror_transform


def drive_frames(root: Path, drive: str) -> list[Path]:
    return sorted((root / "sequences" / drive / "image_2").glob("*.png"))


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--model", action="append", required=True, type=Path)
    ap.add_argument("sets", nargs="+", help="ROOT:00,01,... (odometry layout)")
    a = ap.parse_args()
    drives = [(Path(root), d) for spec in a.sets for root, ds in [spec.rsplit(":", 1)] for d in ds.split(",")]
    print("model | windows | mean |dt| m | mean rotation between deg | mean d tx m | mean d yaw deg")
    for model in a.model:
        source = PoseNetSource(ModelBundle.load(model, need=("pose",)))
        cx = source.model.metadata.camera.cx
        dt, dr, dtx, dyaw = [], [], [], []
        for root, drive in drives:
            frames = [source.prepare(cv2.cvtColor(cv2.imread(str(p)), cv2.COLOR_BGR2RGB))
                      for p in drive_frames(root, drive)]
            for i in range(len(frames) - source.snippet + 1):
                window = frames[i:i + source.snippet]
                own = source.relative_poses(window)
                back = np.stack([mirror_transform(m) for m in
                                 source.relative_poses([mirror_about(f, cx, source.channels_last) for f in window])])
                for p, m in zip(own, back):
                    dt.append(float(np.linalg.norm(p[:3, 3] - m[:3, 3])))
                    rel = invert_transform(p) @ m
                    dr.append(math.degrees(math.acos(np.clip((np.trace(rel[:3, :3]) - 1) / 2, -1.0, 1.0))))
                    dtx.append(float(m[0, 3] - p[0, 3]))
                    dyaw.append(math.degrees(math.atan2(m[0, 2], m[2, 2]) - math.atan2(p[0, 2], p[2, 2])))
        print(f"{model} | {len(dt) // (source.snippet - 1)} | {np.mean(dt):.4f} | {np.mean(dr):.4f} | "
              f"{np.mean(dtx):+.4f} | {np.mean(dyaw):+.4f}")


if __name__ == "__main__":
    main()
