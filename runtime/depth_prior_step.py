"""A geometric odometry step refined together with its corners' depths, the depth network's
disparity a prior of finite trust (numpy).

PnP takes each corner's depth as exact, so every error of the depth network goes into the motion.
Here the step T_{t->t+1} is refined over the motion (6 parameters) and every corner's inverse depth
rho (1/m) at once: per corner, its reprojection in frame t+1 (pixels, Huber) and its disparity
against the network's, divided by ``sigma_px`` (pixels of the frame). A far corner, whose disparity
is a pixel or two, is held by its prior only loosely and fixes the rotation; near corners fix the
scale, which still comes from the depth network alone (metres, nothing fitted). Gauss-Newton with
the inverse depths eliminated (Schur complement): a 6 x 6 system an iteration.
"""

from __future__ import annotations

import cv2
import numpy as np

__all__ = ["refine_with_depth_priors"]


def _skew(v: np.ndarray) -> np.ndarray:
    """[N, 3, 3] cross-product matrices of v [N, 3]."""
    z = np.zeros(len(v))
    return np.stack([np.stack([z, -v[:, 2], v[:, 1]], 1), np.stack([v[:, 2], z, -v[:, 0]], 1),
                     np.stack([-v[:, 1], v[:, 0], z], 1)], 1)


def _normal_equations(rays: np.ndarray, obs: np.ndarray, rho: np.ndarray, rho0: np.ndarray, sigma: np.ndarray,
                      R: np.ndarray, t: np.ndarray, f: np.ndarray,
                      huber_px: float) -> tuple[np.ndarray, np.ndarray, tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """(reduced 6 x 6 matrix, its right side, the per-corner terms) of one Gauss-Newton step at inverse
    depths ``rho`` [N] and motion (R [3, 3], t [3]); the arguments as ``refine_with_depth_priors``'."""
    rr = rays @ R.T
    q = rr + rho[:, None] * t                                      # [N, 3]: frame t+1 ray times depth ratio
    qz = np.maximum(q[:, 2], 1e-6)
    res = (q[:, :2] / qz[:, None] - obs) * f                       # [N, 2] px
    dpi = np.zeros((len(q), 2, 3))
    dpi[:, 0, 0], dpi[:, 1, 1] = f[0] / qz, f[1] / qz
    dpi[:, 0, 2], dpi[:, 1, 2] = -f[0] * q[:, 0] / qz ** 2, -f[1] * q[:, 1] / qz ** 2
    j_x = np.concatenate([-dpi @ _skew(rr), dpi * rho[:, None, None]], axis=2)  # [N, 2, 6]: rotation, t
    j_rho = dpi @ t                                                # [N, 2]
    norm = np.linalg.norm(res, axis=1)
    w = np.where(norm < huber_px, 1.0, huber_px / np.maximum(norm, 1e-12))
    h_xx = np.einsum("n,nai,naj->ij", w, j_x, j_x)
    h_xr = np.einsum("n,nai,na->ni", w, j_x, j_rho)                # [N, 6]
    h_rr = w * np.einsum("na,na->n", j_rho, j_rho) + 1.0 / sigma ** 2
    g_x = np.einsum("n,nai,na->i", w, j_x, res)
    g_r = w * np.einsum("na,na->n", j_rho, res) + (rho - rho0) / sigma ** 2
    k = h_xr / h_rr[:, None]
    return h_xx - k.T @ h_xr + 1e-6 * np.eye(6), -(g_x - k.T @ g_r), (h_xr, h_rr, g_r)


def refine_with_depth_priors(T: np.ndarray, p0: np.ndarray, p1: np.ndarray, rho0: np.ndarray, K: np.ndarray,
                             sigma_rho: np.ndarray, huber_px: float, iterations: int = 8) -> np.ndarray:
    """T [4, 4] (T_{t->t+1}, m) refined: corners ``p0`` [N, 2] of frame t (px of the camera ``K`` [3, 3])
    seen at ``p1`` [N, 2] in frame t+1, their prior inverse depths ``rho0`` [N] (1/m, 0 = at infinity)
    with sigmas ``sigma_rho`` [N] (1/m); ``huber_px``: where the reprojection's loss turns linear."""
    f = np.array([K[0, 0], K[1, 1]])
    rays = np.stack([(p0[:, 0] - K[0, 2]) / f[0], (p0[:, 1] - K[1, 2]) / f[1], np.ones(len(p0))], 1)
    obs = np.stack([(p1[:, 0] - K[0, 2]) / f[0], (p1[:, 1] - K[1, 2]) / f[1]], 1)
    R, t, rho = T[:3, :3].copy(), T[:3, 3].copy(), rho0.astype(np.float64).copy()
    for _ in range(iterations):
        A, b, (h_xr, h_rr, g_r) = _normal_equations(rays, obs, rho, rho0, sigma_rho, R, t, f, huber_px)
        dx = np.linalg.solve(A, b)
        R = cv2.Rodrigues(dx[:3])[0] @ R
        t = t + dx[3:]
        rho = np.maximum(rho - (g_r + h_xr @ dx) / h_rr, 0.0)
        if np.abs(dx).max() < 1e-7:
            break
    out = np.eye(4)
    out[:3, :3], out[:3, 3] = R, t
    return out
