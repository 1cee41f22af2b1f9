"""The reference: geometric odometry (undemon.runtime.geometric, default settings) on the drives' exact
rendered depth instead of the depth network's, scored with the project's pose metrics (undemon.eval).

The exact depth enters as the depth network's output would: disparity in fractions of the width
(undemon.disparity), sampled and converted back by the same code. Writes pose_SET_SEQ_exact-depth.json
in OUT (the layout eval_methods.sh writes, so that table.py reads both).

    python exact_depth.py DATA_DIR OUT_DIR
"""
import json
import sys
from pathlib import Path

import numpy as np

from undemon.disparity import disparity_px_from_depth
from undemon.eval.pose_metrics import evaluate_trajectory
from undemon.formats.calib import camera_from_odometry_calib
from undemon.formats.depth_png import read_depth_png
from undemon.formats.image import read_image
from undemon.formats.poses import read_kitti_poses
from undemon.runtime.bundle import ModelBundle
from undemon.runtime.geometric import GeometricOdometry
from undemon.runtime.motion import PoseNetSource

BASELINE = 0.54  # the synthetic rig's


def drive(seq: Path, gt: Path, source: PoseNetSource) -> dict:
    files = sorted((seq / "image_2").glob("*.png"))
    first = read_image(files[0])
    camera, _ = camera_from_odometry_calib(seq / "calib.txt", first.shape[1], first.shape[0])
    odo = GeometricOdometry(source)
    poses = []
    for f in files:
        depth = read_depth_png(seq / "depth_2" / f"{f.stem}.png")
        disparity = disparity_px_from_depth(np.where(depth > 0, depth, np.nan), camera.fx, BASELINE) / camera.width
        poses += odo.push(read_image(f), disparity, camera, BASELINE)
    poses += odo.finish()
    m = evaluate_trajectory(np.asarray(read_kitti_poses(gt)), np.stack(poses), 3)
    m["steps"] = odo.summary()
    return m


def main() -> None:
    data, out = Path(sys.argv[1]), Path(sys.argv[2])
    out.mkdir(parents=True, exist_ok=True)
    source = PoseNetSource(ModelBundle.load(None, need=("pose",)))
    for set_ in ("heldout", "heldout-wide", "heldout-close"):
        for seq in sorted((data / set_ / "sequences").iterdir()):
            m = drive(seq, data / set_ / "poses" / f"{seq.name}.txt", source)
            (out / f"pose_{set_}_{seq.name}_exact-depth.json").write_text(json.dumps({"sequences": {seq.name: m}},
                                                                                      indent=1, default=float))
            print(f"{set_:14} {seq.name}  t_err {m['t_err_pct']:6.2f}%  ATE snip {m['ate_snippet_m']:.4f} m  "
                  f"length {m['length_ratio']:.3f}  {m['steps']}", flush=True)


if __name__ == "__main__":
    main()
