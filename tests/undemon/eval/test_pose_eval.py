"""undemon/eval/pose_eval.py: trajectories scored by a library call against cases with known answers."""

from __future__ import annotations

import numpy as np
import pytest

from undemon.errors import BadInputError
from undemon.eval.pose_eval import PoseSequence, evaluate_poses


def _drive(n: int = 40, step_m: float = 1.0) -> np.ndarray:
    """Camera-to-world poses of a gentle left turn, ``step_m`` metres a frame."""
    poses = np.tile(np.eye(4), (n, 1, 1))
    for i in range(n):
        yaw = 0.01 * i
        poses[i, :3, :3] = [[np.cos(yaw), 0, np.sin(yaw)], [0, 1, 0], [-np.sin(yaw), 0, np.cos(yaw)]]
        poses[i, :3, 3] = [step_m * np.sin(0.005 * i) * i, 0.0, step_m * i]
    return poses


def test_the_truth_has_no_error_and_a_doubled_path_is_twice_as_long() -> None:
    gt = _drive()
    double = gt.copy()
    double[:, :3, 3] *= 2
    result = evaluate_poses([PoseSequence("same", gt, gt), PoseSequence("double", gt, double)], snippet=3)
    same = result.per_sequence["same"]
    assert same["ate_snippet_m"] == pytest.approx(0.0, abs=1e-9)
    assert same["ate_se3_rmse_m"] == pytest.approx(0.0, abs=1e-9)
    assert result.per_sequence["double"]["length_ratio"] == pytest.approx(2.0)
    assert result.per_sequence["double"]["ate_sim3_rmse_m"] == pytest.approx(0.0, abs=1e-6)  # a scale fits it
    report = result.report()
    assert report["snippet"] == 3 and list(report["sequences"]) == ["same", "double"]
    assert report["length_ratio"] == pytest.approx(1.5)  # the mean over the two


def test_frame_counts_must_match_and_cover_a_snippet() -> None:
    gt = _drive()
    with pytest.raises(BadInputError, match="pred.txt: 39 poses, but gt.txt has 40"):
        evaluate_poses([PoseSequence("a", gt, gt[:-1], "gt.txt", "pred.txt")])
    with pytest.raises(BadInputError, match="gt.txt: 2 poses, fewer than --snippet 3"):
        evaluate_poses([PoseSequence("a", gt[:2], gt[:2], "gt.txt", "pred.txt")])
