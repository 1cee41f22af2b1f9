"""Tables in the paper's column order, the cv2 trajectory figure, and the torch-free import."""

import math
import subprocess
import sys

import cv2
import numpy as np
import pytest

from undemon.errors import OutputError
from undemon.eval.tables import format_depth_table, format_pose_table, mean_over_sequences
from undemon.eval.trajectory_plot import draw_trajectory_panel, save_trajectory_plot


def test_depth_table_column_order_and_values():
    m = {"abs_rel": 0.1396, "sq_rel": 1.1497, "rmse": 5.571, "rmse_log": 0.238, "d1": 0.81, "d2": 0.93, "d3": 0.968}
    text = format_depth_table({"garg 80 m": m})
    header, _, row = text.splitlines()
    cols = ["Abs Rel", "Sq Rel", "RMSE", "RMSE log", "|", "d<1.25", "d<1.25^2", "d<1.25^3"]
    positions = [header.index(c) for c in cols]
    assert positions == sorted(positions)
    assert row.split()[3:] == ["0.1396", "1.1497", "5.5710", "0.2380", "|", "0.8100", "0.9300", "0.9680"]
    assert "D1-all" not in header
    with_d1 = format_depth_table({"kitti": {**m, "d1_all": 29.6}})
    assert with_d1.splitlines()[0].index("D1-all") < with_d1.splitlines()[0].index("|")


def test_pose_table_has_a_nan_aware_mean():
    per = {"09": {"ate_snippet_m": 0.1, "t_err_pct": float("nan")}, "10": {"ate_snippet_m": 0.3, "t_err_pct": 4.0}}
    mean = mean_over_sequences(per, ["ate_snippet_m", "t_err_pct", "rpe_rot_rmse_deg"])
    assert mean["ate_snippet_m"] == pytest.approx(0.2) and mean["t_err_pct"] == 4.0
    assert math.isnan(mean["rpe_rot_rmse_deg"])
    lines = format_pose_table(per).splitlines()
    assert lines[-1].startswith("mean") and "0.2000" in lines[-1] and "4.0000" in lines[-1]
    assert "n/a" in lines[2]  # sequence 09's NaN devkit error
    assert len(format_pose_table({"09": per["09"]}).splitlines()) == 3  # no mean row for one sequence


def test_trajectory_plot_draws_both_paths(tmp_path):
    n = 100
    gt = np.tile(np.eye(4), (n, 1, 1))
    gt[:, 2, 3] = np.arange(n)  # straight ahead along z
    pred = gt.copy()
    pred[:, 0, 3] = 0.2 * np.arange(n)  # drifts right
    img = draw_trajectory_panel(gt[:, [0, 2], 3], pred[:, [0, 2], 3], "09", size=400)
    green = (img[:, :, 1] > 120) & (img[:, :, 0] < 100) & (img[:, :, 2] < 100)
    red = (img[:, :, 2] > 180) & (img[:, :, 1] < 90)
    assert green.sum() > 200 and red.sum() > 200
    # ground truth is vertical (constant x): its pixels lie in a narrow column band (legend aside)
    ys, xs = np.nonzero(green[100:])
    assert xs.max() - xs.min() < 8
    out = tmp_path / "traj.png"
    save_trajectory_plot(out, [("09", gt, pred), ("10", gt, gt)], size=300)
    saved = cv2.imread(str(out))
    assert saved.shape == (300, 600, 3)
    with pytest.raises(OutputError):
        save_trajectory_plot(tmp_path / "traj.unknownext", [("09", gt, pred)])
    assert sorted(p.name for p in tmp_path.iterdir()) == ["traj.png"]  # no temporary file left


def test_eval_does_not_import_torch():
    code = ("import sys, undemon.eval, undemon.eval.depth_data, undemon.eval.trajectory_plot; "
            "print('torch' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"
