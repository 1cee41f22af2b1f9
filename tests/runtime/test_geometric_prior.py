"""The geometric step's second start from the last step's motion (``solve_step``'s ``prior``): a wrong
turn traded against a sideways move gives way to the motion the corners agree with; a prior far off, or
the option off, leaves the step as RANSAC found it."""

from __future__ import annotations

import dataclasses

import numpy as np

from undemon.runtime import geometric
from undemon.runtime.geometric import GeometricSettings, StepResult, solve_step, translation_given_rotation
from undemon.runtime.transforms import euler_to_matrix

K = np.array([[700.0, 0.0, 600.0], [0.0, 700.0, 180.0], [0.0, 0.0, 1.0]])
WIDTH, BASELINE = 1242, 0.54
T_TRUE = np.eye(4)
T_TRUE[:3, :3] = euler_to_matrix(np.radians([0.1, -0.6, 0.05]))
T_TRUE[:3, 3] = [0.02, -0.01, 1.0]  # m: a car's step forward in a gentle turn
SETTINGS = GeometricSettings()


def _corners(seed: int = 0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(p0 [N, 2] px in frame t, p1 [N, 2] px in frame t+1 under T_TRUE with 0.1 px noise, depths [N] m)."""
    rng = np.random.default_rng(seed)
    obj = np.concatenate([rng.uniform([-6, 0.5, 5], [6, 1.6, 25], (60, 3)),     # the road and what stands on it
                          rng.uniform([-15, -5, 25], [15, 1.0, 55], (140, 3))])  # the far field
    q = obj @ T_TRUE[:3, :3].T + T_TRUE[:3, 3]
    p0 = obj[:, :2] / obj[:, 2:] * K[[0, 1], [0, 1]] + K[[0, 1], [2, 2]]
    p1 = q[:, :2] / q[:, 2:] * K[[0, 1], [0, 1]] + K[[0, 1], [2, 2]] + rng.normal(0, 0.1, (len(obj), 2))
    return p0, p1, obj[:, 2]


def _solver(p0: np.ndarray, p1: np.ndarray, z: np.ndarray) -> geometric._StepSolve:
    ok, obj = geometric._lifted(p0, z, K, SETTINGS, BASELINE)
    return geometric._StepSolve(p0, p1, z, K, SETTINGS, SETTINGS.ransac_px * 3, BASELINE, WIDTH, ok, obj,
                                p1[ok].astype(np.float64))


def _angle_deg(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.degrees(np.arccos(np.clip((np.trace(a[:3, :3] @ b[:3, :3].T) - 1) / 2, -1, 1))))


def test_a_turn_traded_against_a_sideways_move_gives_way_to_the_last_motion() -> None:
    p0, p1, z = _corners()
    solver = _solver(p0, p1, z)
    wrong = np.eye(4)
    wrong[:3, :3] = euler_to_matrix(np.radians([0.1, 0.4, 0.05]))  # a degree off in yaw
    wrong[:3, 3] = translation_given_rotation(solver.obj, solver.img, K, wrong[:3, :3])  # its best sideways move
    chosen = solver.better_of(StepResult(wrong, 100), prior=T_TRUE)
    assert _angle_deg(chosen.T, T_TRUE) < 0.05, _angle_deg(chosen.T, T_TRUE)
    assert np.linalg.norm(chosen.T[:3, 3] - T_TRUE[:3, 3]) < 0.02, chosen.T[:3, 3]


def test_a_prior_far_off_leaves_the_step_as_ransac_found_it() -> None:
    p0, p1, z = _corners()
    far_off = np.eye(4)
    far_off[:3, 3] = [3.0, 0.0, -2.0]
    alone = solve_step(p0, p1, z, K, SETTINGS, 3.0, BASELINE, WIDTH)
    with_prior = solve_step(p0, p1, z, K, SETTINGS, 3.0, BASELINE, WIDTH, prior=far_off)
    assert _angle_deg(alone.T, T_TRUE) < 0.05
    np.testing.assert_array_equal(with_prior.T, alone.T)


def test_margin_zero_turns_the_second_start_off() -> None:
    p0, p1, z = _corners(seed=1)
    off = dataclasses.replace(SETTINGS, motion_prior_margin=0.0)
    nudged = T_TRUE.copy()
    nudged[:3, 3] *= 1.05
    alone = solve_step(p0, p1, z, K, off, 3.0, BASELINE, WIDTH)
    np.testing.assert_array_equal(solve_step(p0, p1, z, K, off, 3.0, BASELINE, WIDTH, prior=nudged).T, alone.T)
