"""``refine_with_depth_priors`` against motions built here: it keeps an exact step, finds the step
from a wrong start, and gives a rotation PnP cannot when the far corners' depths are biased."""

from __future__ import annotations

import cv2
import numpy as np

from undemon.runtime.depth_prior_step import refine_with_depth_priors

K = np.array([[240.0, 0.0, 207.0], [0.0, 240.0, 62.0], [0.0, 0.0, 1.0]])  # a KITTI frame tracked at 414 px


def _motion(yaw_deg: float, t: tuple[float, float, float]) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3] = cv2.Rodrigues(np.array([0.0, np.radians(yaw_deg), 0.0]))[0]
    T[:3, 3] = t
    return T


def _scene(T: np.ndarray, n: int = 300, seed: int = 0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(corners p0 [n, 2] px, where T puts them p1 [n, 2] px, true depths [n] m): 3-80 m, in view."""
    rng = np.random.default_rng(seed)
    z = rng.uniform(3.0, 80.0, n)
    p0 = np.stack([rng.uniform(10, 404, n), rng.uniform(5, 120, n)], 1)
    X = np.stack([(p0[:, 0] - K[0, 2]) / K[0, 0] * z, (p0[:, 1] - K[1, 2]) / K[1, 1] * z, z], 1)
    Y = X @ T[:3, :3].T + T[:3, 3]
    p1 = Y[:, :2] / Y[:, 2:] * K[[0, 1], [0, 1]] + K[[0, 1], [2, 2]]
    return p0, p1, z


def _angle_deg(A: np.ndarray, B: np.ndarray) -> float:
    return float(np.degrees(np.linalg.norm(cv2.Rodrigues(A[:3, :3] @ B[:3, :3].T)[0])))


def test_an_exact_step_is_kept_and_a_wrong_start_finds_it() -> None:
    truth = _motion(1.5, (0.05, 0.01, 1.0))
    p0, p1, z = _scene(truth)
    sigma = np.full(len(z), 0.05)
    kept = refine_with_depth_priors(truth, p0, p1, 1.0 / z, K, sigma, huber_px=1.0)
    np.testing.assert_allclose(kept, truth, atol=1e-8)
    found = refine_with_depth_priors(_motion(0.5, (0.0, 0.0, 0.8)), p0, p1, 1.0 / z, K, sigma, huber_px=1.0,
                                     iterations=20)
    assert _angle_deg(found, truth) < 1e-4
    np.testing.assert_allclose(found[:3, 3], truth[:3, 3], atol=1e-4)


def test_biased_far_depths_bend_pnp_but_not_the_refined_rotation() -> None:
    truth = _motion(2.0, (0.0, 0.0, 1.2))
    p0, p1, z = _scene(truth, seed=1)
    biased = np.where(z > 20.0, z * 0.75, z)  # the far field read too near, as a depth network does
    obj = np.stack([(p0[:, 0] - K[0, 2]) / K[0, 0] * biased, (p0[:, 1] - K[1, 2]) / K[1, 1] * biased, biased], 1)
    _, rvec, tvec = cv2.solvePnP(obj, p1, K, None, flags=cv2.SOLVEPNP_ITERATIVE)
    pnp = np.eye(4)
    pnp[:3, :3], pnp[:3, 3] = cv2.Rodrigues(rvec)[0], tvec[:, 0]
    sigma = np.full(len(z), 10.0 / 256 * 414 / (K[0, 0] * 0.54))  # the runtime's default at this width
    refined = refine_with_depth_priors(pnp, p0, p1, 1.0 / biased, K, sigma, huber_px=1.0)
    assert _angle_deg(pnp, truth) > 0.02
    assert _angle_deg(refined, truth) < _angle_deg(pnp, truth) / 5


def test_corners_at_infinity_take_part() -> None:
    truth = _motion(-1.0, (0.02, 0.0, 0.9))
    p0, p1, z = _scene(truth, seed=2)
    rho0 = 1.0 / z
    rho0[:50] = 0.0  # no depth prior beyond "far": a sky-line corner
    out = refine_with_depth_priors(truth, p0, p1, rho0, K, np.full(len(z), 0.05), huber_px=1.0)
    assert np.isfinite(out).all() and _angle_deg(out, truth) < 0.05
