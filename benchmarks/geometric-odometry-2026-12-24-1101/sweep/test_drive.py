"""The drive of tests/runtime/test_geometric.py (make_sequence(seed=0, index=0, frames=130, height=96, width=192,
preset="heldout"), exact depth): the final settings against 10 Lucas-Kanade iterations and 200 corners.

    python test_drive.py > test_drive-DATE-HHMM.txt
"""
import numpy as np

from undemon.data.synth import make_sequence
from undemon.disparity import disparity_px_from_depth
from undemon.eval.pose_metrics import evaluate_trajectory
from undemon.runtime.bundle import ModelBundle
from undemon.runtime.geometric import GeometricOdometry, GeometricSettings
from undemon.runtime.motion import PoseNetSource

BASELINE = 0.54


def main() -> None:
    seq = make_sequence(seed=0, index=0, frames=130, height=96, width=192, preset="heldout")
    frames = [seq.render(i) for i in range(130)]
    cam = seq.camera
    disparities = [disparity_px_from_depth(f.depth, cam.fx, BASELINE) / cam.width for f in frames]
    source = PoseNetSource(ModelBundle.load(None, need=("pose",), backend="onnxruntime"))
    for name, kw in (("final", {}), ("10 Lucas-Kanade iterations", {"lk_iterations": 10}),
                     ("200 corners", {"max_corners": 200})):
        odo = GeometricOdometry(source, GeometricSettings(**kw))
        poses = [p for f, d in zip(frames, disparities) for p in odo.push(f.left, d, cam, BASELINE)] + odo.finish()
        m = evaluate_trajectory(seq.trajectory.poses, np.stack(poses), 3)
        print(f"{name:28} t_err {m['t_err_pct']:.2f}%  snippet ATE {m['ate_snippet_m']:.4f} m  "
              f"length {m['length_ratio']:.4f}  {odo.summary()}", flush=True)


if __name__ == "__main__":
    main()
