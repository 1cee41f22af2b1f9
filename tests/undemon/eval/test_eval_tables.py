"""Tables in the paper's column order, and the torch-free import."""

import math
import subprocess
import sys

import pytest

from undemon.eval.tables import format_depth_table, format_pose_table, mean_over_sequences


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


def test_eval_does_not_import_torch():
    code = ("import sys, undemon.eval, undemon.eval.depth_data, undemon.eval.tables; "
            "print('torch' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"
