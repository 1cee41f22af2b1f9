"""Pose metrics on hand-made trajectories with errors computed by hand."""

import math

import numpy as np
import pytest

from undemon.errors import BadInputError
from undemon.eval.kitti_devkit import kitti_devkit_errors, kitti_devkit_segments, trajectory_distances
from undemon.eval.pose_metrics import (
    POSE_METRIC_KEYS,
    ate_rmse,
    evaluate_trajectory,
    rpe,
    snippet_ate,
    snippet_rotation_error,
    umeyama,
)


def rot_y(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])


def rot_axis(axis, a):
    axis = np.asarray(axis, float) / np.linalg.norm(axis)
    K = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    return np.eye(3) + math.sin(a) * K + (1 - math.cos(a)) * K @ K


def straight_line(n: int, step: float = 1.0) -> np.ndarray:
    """[n, 4, 4] camera driving forward (+z) ``step`` metres per frame."""
    T = np.tile(np.eye(4), (n, 1, 1))
    T[:, 2, 3] = step * np.arange(n)
    return T


def curvy(n: int, seed: int = 0) -> np.ndarray:
    """A random smooth trajectory chained from small motions (C_{t+1} = C_t @ M_t)."""
    rng = np.random.default_rng(seed)
    C = [np.eye(4)]
    for _ in range(n - 1):
        M = np.eye(4)
        M[:3, :3] = rot_axis(rng.normal(size=3), rng.normal(0, 0.02))
        M[:3, 3] = [rng.normal(0, 0.1), rng.normal(0, 0.02), 1.0 + rng.normal(0, 0.1)]
        C.append(C[-1] @ M)
    return np.stack(C)


def test_ground_truth_against_itself_gives_zero():
    gt = curvy(300)
    m = evaluate_trajectory(gt, gt.copy(), snippet=3)
    for k in POSE_METRIC_KEYS:
        assert m[k] == pytest.approx(0.0, abs=1e-6), k
    assert m["notes"] == [] and m["num_frames"] == 300
    assert m["step_corr"] == pytest.approx(1.0) and m["length_ratio"] == pytest.approx(1.0)
    assert m["length_m"] == pytest.approx(trajectory_distances(gt)[-1])


def test_constant_offset():
    gt = curvy(120, seed=1)
    pred = gt.copy()
    pred[:, :3, 3] += np.array([1.0, -2.0, 2.0])  # world offset of 3 m
    assert ate_rmse(gt, pred, "none") == pytest.approx(3.0)
    assert ate_rmse(gt, pred, "se3") == pytest.approx(0.0, abs=1e-9)
    assert snippet_ate(gt, pred, 3) == pytest.approx(0.0, abs=1e-9)  # relative to the snippet start
    assert rpe(gt, pred) == pytest.approx((0.0, 0.0), abs=1e-6)


def test_known_scale_factor():
    n, s = 1000, 0.9
    gt = straight_line(n)
    pred = straight_line(n, step=s)
    for k in (3, 5):
        # snippet positions j and s*j (j = 0..k-1): error |1 - s| sqrt(sum j^2) / k for every snippet
        expect = (1 - s) * math.sqrt(sum(j * j for j in range(k))) / k
        assert snippet_ate(gt, pred, k) == pytest.approx(expect)
        assert snippet_ate(gt, pred, k, scale_align=True) == pytest.approx(0.0, abs=1e-9)
    assert ate_rmse(gt, pred, "sim3") == pytest.approx(0.0, abs=1e-6)
    # rigid alignment centres both lines: residual (1 - s) (i - mean i)
    assert ate_rmse(gt, pred, "se3") == pytest.approx((1 - s) * np.std(np.arange(n)), rel=1e-6)
    assert ate_rmse(gt, pred, "none") == pytest.approx((1 - s) * math.sqrt(np.mean(np.arange(n) ** 2.0)))
    t_rmse, r_rmse = rpe(gt, pred)
    assert t_rmse == pytest.approx(1 - s) and r_rmse == pytest.approx(0.0, abs=1e-9)
    t_err, r_err = kitti_devkit_errors(gt, pred)
    # each segment of length L spans L + 1 frames of 1 m (strictly longer than L): error (1 - s)(L + 1) / L
    per_seg = [(1 - s) * (L + 1) / L for L in range(100, 900, 100) for f in range(0, n, 10) if f + L + 1 <= n - 1]
    assert t_err == pytest.approx(100.0 * np.mean(per_seg))
    assert r_err == pytest.approx(0.0, abs=1e-6)


def test_devkit_segment_logic_on_a_straight_line():
    n = 1000
    seg = kitti_devkit_segments(straight_line(n), straight_line(n))
    for L in range(100, 900, 100):
        firsts = seg[seg[:, 3] == L, 0]
        # first frames every 10 frames whose last frame f + L + 1 exists
        assert list(firsts) == list(range(0, 999 - L, 10)), L
    assert seg.shape[0] == sum(len(range(0, 999 - L, 10)) for L in range(100, 900, 100))
    # speed at 10 Hz: L metres over L + 2 frames (both ends counted)
    first_100 = seg[(seg[:, 3] == 100) & (seg[:, 0] == 0)][0]
    assert first_100[4] == pytest.approx(100 / (0.1 * 102))


def test_known_rotation_drift():
    n, w = 1000, 1e-4  # pred heading drifts by w rad per frame (= per metre), positions exact
    gt = straight_line(n)
    pred = gt.copy()
    for i in range(n):
        pred[i, :3, :3] = rot_y(w * i)
    _, r_rmse = rpe(gt, pred)
    assert r_rmse == pytest.approx(math.degrees(w), rel=1e-6)
    for k in (3, 5):
        # snippet rotations w*j: sum_j w j / k = w (k - 1) / 2
        assert snippet_rotation_error(gt, pred, k) == pytest.approx(w * (k - 1) / 2, rel=1e-6)
    t_err, r_err = kitti_devkit_errors(gt, pred)
    segs = [(f, L) for L in range(100, 900, 100) for f in range(0, n, 10) if f + L + 1 <= n - 1]
    # rotation error of a segment: w (L + 1) rad over L metres
    expect_r = np.mean([w * (L + 1) / L for f, L in segs]) * 180 / math.pi * 100
    assert r_err == pytest.approx(expect_r, rel=1e-6)
    # translation: ||(0,0,L+1) - R_y(-w f)(0,0,L+1)|| = 2 (L + 1) sin(w f / 2)
    expect_t = np.mean([2 * (L + 1) * math.sin(w * f / 2) / L for f, L in segs]) * 100
    assert t_err == pytest.approx(expect_t, rel=1e-6)


def test_short_trajectory_has_no_devkit_segment():
    gt = straight_line(50)
    m = evaluate_trajectory(gt, straight_line(50, 1.1), snippet=5)
    assert math.isnan(m["t_err_pct"]) and math.isnan(m["r_err_deg_per_100m"])
    assert "not longer than 100 m" in m["notes"][0]
    assert m["ate_snippet_m"] > 0


def test_umeyama_recovers_a_similarity():
    rng = np.random.default_rng(3)
    src = rng.normal(size=(50, 3))
    R = rot_axis([1, 2, 3], 0.7)
    t = np.array([1.0, -2.0, 0.5])
    dst = 2.5 * src @ R.T + t
    R_e, t_e, s_e = umeyama(src, dst, with_scale=True)
    assert np.allclose(R_e, R) and np.allclose(t_e, t) and s_e == pytest.approx(2.5)
    R_e, t_e, s_e = umeyama(src, src @ R.T + t, with_scale=False)
    assert np.allclose(R_e, R) and s_e == 1.0
    # a mirrored target still yields a proper rotation
    R_m, _, _ = umeyama(src, src * np.array([1, 1, -1]), with_scale=False)
    assert np.linalg.det(R_m) == pytest.approx(1.0)


def test_ate_alignment_removes_a_rigid_and_a_similarity_transform():
    gt = curvy(200, seed=2)
    T = np.eye(4)
    T[:3, :3] = rot_axis([0, 1, 0.2], 0.4)
    T[:3, 3] = [3.0, 1.0, -2.0]
    rigid = T @ gt
    assert ate_rmse(gt, rigid, "se3") == pytest.approx(0.0, abs=1e-8)
    scaled = rigid.copy()
    scaled[:, :3, 3] *= 0.5
    assert ate_rmse(gt, scaled, "sim3") == pytest.approx(0.0, abs=1e-8)
    assert ate_rmse(gt, scaled, "se3") > 1.0


def test_bad_input():
    with pytest.raises(BadInputError, match="100 ground-truth poses but 99"):
        evaluate_trajectory(straight_line(100), straight_line(99))
    with pytest.raises(BadInputError, match="fewer than the snippet"):
        snippet_ate(straight_line(2), straight_line(2), 3)
    with pytest.raises(BadInputError, match="shape"):
        ate_rmse(np.zeros((5, 3, 3)), np.zeros((5, 3, 3)))
    with pytest.raises(BadInputError, match="se3, sim3 or none"):
        ate_rmse(straight_line(5), straight_line(5), "bogus")


def _straight(steps) -> np.ndarray:
    """Camera-to-world poses [N, 4, 4] driving forward (+z) by the given steps, metres."""
    z = np.concatenate([[0.0], np.cumsum(steps)])
    poses = np.repeat(np.eye(4)[None], len(z), axis=0)
    poses[:, 2, 3] = z
    return poses


def test_step_correlation_and_length_ratio_by_hand() -> None:
    from undemon.eval.pose_metrics import step_correlation

    gt = _straight([1.0, 2.0, 0.0, 3.0])
    assert step_correlation(gt, _straight([2.0, 4.0, 0.0, 6.0])) == pytest.approx(1.0)
    assert step_correlation(gt, _straight([3.0, 2.0, 3.0, 0.0])) < 0
    assert np.isnan(step_correlation(gt, _straight([1.5] * 4)))  # a constant speed follows nothing
    m = evaluate_trajectory(gt, _straight([2.0, 4.0, 0.0, 6.0]), snippet=3)
    assert m["length_ratio"] == pytest.approx(2.0) and m["step_corr"] == pytest.approx(1.0)


def test_a_nearly_constant_speed_is_noted_beside_the_step_correlation() -> None:
    """speed_variation is std / mean of the steps; below 5% evaluate_trajectory says the step
    correlation says little, above it (and for a ground truth that stands still) it does not."""
    from undemon.eval.pose_metrics import speed_variation

    steady = _straight([0.60, 0.61, 0.59, 0.60])  # std 0.00707 m, mean 0.6 m: 1.2%
    assert speed_variation(steady) == pytest.approx(np.std([0.60, 0.61, 0.59, 0.60]) / 0.6)
    assert np.isnan(speed_variation(_straight([0.0, 0.0, 0.0]))) and np.isnan(speed_variation(_straight([1.0])))
    notes = evaluate_trajectory(steady, _straight([0.5, 0.7, 0.6, 0.6]), snippet=3)["notes"]
    assert any("speed varies by only 1.2%" in n and "step correlation says little" in n for n in notes)
    varied = evaluate_trajectory(_straight([0.4, 0.8, 0.6, 0.6]), _straight([0.5, 0.7, 0.6, 0.6]), snippet=3)
    assert not any("step correlation" in n for n in varied["notes"])
