"""Where the depth network's depth at the corners the geometry tracks is off: the median true / predicted
depth (both sampled bilinearly at the corners) by the true depth, on every third frame of heldout drives 00
and 01 (runtime/geometric.py's tracking and sampling; the bundled model, OpenVINO int8).

    python corner_depth.py DATA_DIR [MODEL_DIR] > corner_depth-DATE-HHMM.txt   (MODEL_DIR: another model folder)
"""
import sys
from pathlib import Path

import cv2
import numpy as np

from undemon.disparity import disparity_px_from_depth
from undemon.formats.calib import camera_from_odometry_calib
from undemon.formats.depth_png import read_depth_png
from undemon.runtime.bundle import ModelBundle
from undemon.runtime.depth import DepthEstimator
from undemon.runtime.geometric import GeometricSettings, grey8, sample_depth, track_corners


def main() -> None:
    data = Path(sys.argv[1])
    bundle = ModelBundle.load(Path(sys.argv[2]) if len(sys.argv) > 2 else None, need=("disp",))
    depth, baseline, settings = DepthEstimator(bundle), bundle.disp.metadata.baseline_m, GeometricSettings()
    pairs = []
    for name in ("00", "01"):
        seq = data / "heldout" / "sequences" / name
        files = sorted((seq / "image_2").glob("*.png"))
        for t in range(0, len(files) - 1, 3):
            a, b = (cv2.imread(str(f))[:, :, ::-1].copy() for f in files[t:t + 2])
            camera, _ = camera_from_odometry_calib(seq / "calib.txt", a.shape[1], a.shape[0])
            p0, _ = track_corners(grey8(a), grey8(b), settings)
            gt = read_depth_png(seq / "depth_2" / f"{files[t].stem}.png")
            with np.errstate(divide="ignore"):
                exact = disparity_px_from_depth(np.where(gt > 0, gt, np.nan), camera.fx, baseline) / camera.width
            pred = depth.run_network(depth.network_input(a))
            zt, zp = sample_depth(exact, p0, camera, baseline), sample_depth(pred, p0, camera, baseline)
            ok = np.isfinite(zt) & np.isfinite(zp)
            pairs.append(np.stack([zt[ok], zp[ok]], 1))
    z = np.concatenate(pairs)
    print("true depth m   corners   median true / predicted")
    for lo, hi in ((0, 5), (5, 10), (10, 15), (15, 20), (20, 30), (30, 40), (40, 80)):
        m = (z[:, 0] >= lo) & (z[:, 0] < hi)
        print(f"{lo:3d}-{hi:<3d}        {m.sum():6d}   {np.median(z[m, 0] / z[m, 1]):.3f}")


if __name__ == "__main__":
    main()
