"""The variants tried and dropped, on the held-out drives (heldout 3, heldout-wide 2, heldout-close 3).

Each variant runs geometric_variants.py (an earlier state of runtime/geometric.py holding the variants, with
its own defaults: 400 corners, a 15 px Lucas-Kanade window over 3 levels, points under 40 m, no second
translation solve), the "final" rows run runtime/geometric.py as committed. The depth network's disparity of
every frame is computed once per drive (the bundled model, OpenVINO int8), the pose network's step is the
fallback. Scored with undemon.eval's evaluate_trajectory (snippet 3); "exact" rows use the rendered depth.

    python sweep.py DATA_DIR > sweep-DATE-HHMM.txt
"""
import sys
from pathlib import Path

import cv2
import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
import geometric_variants as old

from undemon.disparity import disparity_px_from_depth
from undemon.eval.pose_metrics import evaluate_trajectory
from undemon.formats.calib import camera_from_odometry_calib
from undemon.formats.depth_png import read_depth_png
from undemon.formats.poses import read_kitti_poses
from undemon.runtime import geometric as final
from undemon.runtime.bundle import ModelBundle
from undemon.runtime.depth import DepthEstimator
from undemon.runtime.motion import PoseNetSource

SETS = {"heldout": 3, "heldout-wide": 2, "heldout-close": 3}
VARIANTS = [  # (name, module, settings, exact depth)
    ("earlier defaults (40 m)", old, {}, False),
    ("all points under 10 m", old, {"max_depth_m": 10}, False),
    ("all points under 15 m", old, {"max_depth_m": 15}, False),
    ("all points under 20 m", old, {"max_depth_m": 20}, False),
    ("all points under 25 m", old, {"max_depth_m": 25}, False),
    ("all points under 60 m", old, {"max_depth_m": 60}, False),
    ("translation from points under 15 m", old, {"translation_max_depth_m": 15}, False),
    ("translation from points under 8 m", old, {"translation_max_depth_m": 8}, False),
    ("rotation from the essential matrix", old, {"rotation": "essential"}, False),
    ("no corners on depth edges (1.2)", old, {"max_depth_m": 60, "edge_ratio": 1.2}, False),
    ("no corners on depth edges (1.5)", old, {"max_depth_m": 60, "edge_ratio": 1.5}, False),
    ("final (runtime/geometric.py)", final, {}, False),
    ("final, 10 Lucas-Kanade iterations", final, {"lk_iterations": 10}, False),
    ("final, 200 corners", final, {"max_corners": 200}, False),
    ("final, exact depth", final, {}, True),
]


def load(seq: Path, depth: DepthEstimator, baseline: float) -> tuple:
    files = sorted((seq / "image_2").glob("*.png"))
    images = [cv2.imread(str(f))[:, :, ::-1].copy() for f in files]
    h, w = images[0].shape[:2]
    camera, _ = camera_from_odometry_calib(seq / "calib.txt", w, h)
    disp = np.stack([depth.run_network(depth.network_input(im)) for im in images])
    gt = np.stack([read_depth_png(seq / "depth_2" / f"{f.stem}.png") for f in files])
    with np.errstate(divide="ignore"):
        exact = disparity_px_from_depth(np.where(gt > 0, gt, np.nan), camera.fx, baseline) / w
    return images, camera, disp, exact


def main() -> None:
    data = Path(sys.argv[1])
    bundle = ModelBundle.load(None)
    depth, pose = DepthEstimator(bundle), PoseNetSource(bundle)
    baseline = bundle.disp.metadata.baseline_m
    drives = {(s, i): load(data / s / "sequences" / f"{i:02d}", depth, baseline) for s, n in SETS.items()
              for i in range(n)}
    print(f"{'variant':38} " + "  ".join(f"{s:>24}" for s in SETS) + "   (t_err % / snippet ATE m / length x)")
    for name, module, kw, exact in VARIANTS:
        cells = []
        for s, n in SETS.items():
            rows = []
            for i in range(n):
                images, camera, disp, exact_disp = drives[(s, i)]
                odo = module.GeometricOdometry(pose, module.GeometricSettings(**kw))
                poses = [p for im, d in zip(images, exact_disp if exact else disp)
                         for p in odo.push(im, d, camera, baseline)] + odo.finish()
                m = evaluate_trajectory(np.asarray(read_kitti_poses(data / s / "poses" / f"{i:02d}.txt")),
                                        np.stack(poses), 3)
                rows.append((m["t_err_pct"], m["ate_snippet_m"], m["length_ratio"]))
            t, a, length = np.mean(rows, axis=0)
            cells.append(f"{t:6.2f} / {a:.4f} / {length:.3f}")
        print(f"{name:38} " + "  ".join(f"{c:>24}" for c in cells), flush=True)


if __name__ == "__main__":
    main()
