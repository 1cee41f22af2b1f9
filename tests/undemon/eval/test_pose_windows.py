"""Snippet ATE in its two forms: on windows of the chained trajectory (``snippet_ate``) and
SfMLearner's, each window with the network's own prediction (``snippet_ate_windows``), fed by
``WindowRecorder`` around the runtime's real ``Odometry``."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pytest

from undemon.errors import BadInputError
from undemon.eval.pose_metrics import (
    evaluate_trajectory,
    snippet_ate,
    snippet_ate_windows,
    snippet_rotation_error_windows,
    windows_from_relative,
)
from undemon.eval.pose_windows import WindowRecorder
from undemon.runtime.odometry import chain_trajectory
from undemon.runtime.transforms import invert_transform, pose_vec_to_mat
from undemon.snippet import source_indices, target_index


def _drive(n: int, seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    poses = [np.eye(4)]
    for _ in range(n - 1):
        poses.append(poses[-1] @ pose_vec_to_mat(np.array([0.1, 0.02, 1.0, 0.01, 0.05, 0.01]) * rng.normal(1, 0.5, 6)))
    return np.array(poses)


class Network:
    """Answers each window with the drive's T_{target->source}; ``backward_error`` metres are added
    to the estimates of earlier frames (T_{c->j}, j < c) of every window but the first, which the
    chaining never uses."""

    def __init__(self, gt: np.ndarray, snippet: int, backward_error: float = 0.0) -> None:
        self.gt, self.snippet, self.target_index = gt, snippet, target_index(snippet)
        self.backward_error = backward_error

    def prepare(self, frame: int) -> int:
        return frame

    def relative_poses(self, window: Sequence[int]) -> np.ndarray:
        c = self.target_index
        out = []
        for j in source_indices(self.snippet):
            T = invert_transform(self.gt[window[j]]) @ self.gt[window[c]]
            if j < c and window[0] > 0:
                T = T.copy()
                T[0, 3] += self.backward_error
            out.append(T)
        return np.array(out)


@pytest.mark.parametrize("snippet", [2, 3, 5])
def test_the_recorded_windows_of_an_exact_network_are_the_ground_truths(snippet: int) -> None:
    gt = _drive(20)
    recorder = WindowRecorder(Network(gt, snippet))
    poses = np.array(list(chain_trajectory(recorder, range(len(gt)))))
    windows = recorder.windows()
    assert windows.shape == (len(gt) - snippet + 1, snippet, 4, 4)  # one per start frame, in order
    expected = np.array([np.linalg.inv(gt[k]) @ gt[k:k + snippet] for k in range(len(gt) - snippet + 1)])
    np.testing.assert_allclose(windows, expected, atol=1e-9)
    assert snippet_ate_windows(gt, windows) == pytest.approx(0.0, abs=1e-9)
    assert snippet_rotation_error_windows(gt, windows) == pytest.approx(0.0, abs=1e-7)
    assert snippet_ate(gt, poses, snippet) == pytest.approx(0.0, abs=1e-9)


def test_the_forms_differ_where_the_chaining_drops_the_networks_answers() -> None:
    """With 3-frame windows the chained trajectory uses each window's forward estimate only, so
    errors in the backward ones are invisible to the chained snippet ATE and seen by SfMLearner's."""
    gt = _drive(20)
    recorder = WindowRecorder(Network(gt, 3, backward_error=0.3))
    poses = np.array(list(chain_trajectory(recorder, range(len(gt)))))
    np.testing.assert_allclose(poses, gt, atol=1e-9)
    m = evaluate_trajectory(gt, poses, snippet=3, windows=recorder.windows())
    assert m["ate_snippet_m"] == pytest.approx(0.0, abs=1e-9)
    # windows 1..17 of 18: T_{c->0} off by 0.3 m moves frames 1 and 2 relative to frame 0 by 0.3 m,
    # sqrt(2 * 0.3^2) / 3 per window
    assert m["ate_snippet_sfm_m"] == pytest.approx(np.sqrt(2) * 0.3 / 3 * 17 / 18, rel=1e-6)


def test_two_frame_windows_agree_in_both_forms() -> None:
    gt = _drive(15)
    noisy = gt.copy()
    noisy[1:, :3, 3] += np.random.default_rng(1).normal(0, 0.05, (14, 3)).cumsum(0)
    rel = np.array([[invert_transform(noisy[k + 1]) @ noisy[k]] for k in range(14)])  # T_{k->k+1}
    windows = windows_from_relative(rel, 0)
    assert snippet_ate_windows(gt, windows) == pytest.approx(snippet_ate(gt, noisy, 2), rel=1e-9)


def test_window_shapes_are_checked() -> None:
    gt = _drive(10)
    with pytest.raises(BadInputError, match="one per start frame"):
        snippet_ate_windows(gt, np.tile(np.eye(4), (5, 3, 1, 1)))
    with pytest.raises(BadInputError, match="SfMLearner form needs --snippet"):
        evaluate_trajectory(gt, gt, snippet=5, windows=np.tile(np.eye(4), (8, 3, 1, 1)))
