"""Probe: each geometric odometry step refined jointly with the corners' depths, the depth network's
disparity a prior of finite trust instead of a fixed truth.

The runtime (runtime/geometric.py) lifts each tracked corner with the depth network's depth and
solves the step by PnP, so every depth error goes into the motion, and corners beyond 60 m (or
under 1.33 px of disparity) are left out although the far field fixes the rotation best. Here the
step starts from PnP's and is then refined over the motion and every corner's inverse depth:
residuals are the reprojection in frame t+1 (pixels, Huber) and, per corner, its disparity against
the network's (pixels of the tracking image) divided by sigma = A + B x disparity; the far corners
join with their weak prior. Scale still comes from the priors alone (metric, nothing fitted).
The runs replace ``geometric.solve_step`` for their duration; nothing of the product is changed.

Usage: python probe.py DATA_DIR [--variants pnp,joint:1:0.1,...,runtime] [--sets heldout,...]
(DATA_DIR holds heldout/, heldout-wide/, heldout-close/ in the odometry layout; variant
joint:A:B is sigma = A px + B x disparity; rotation:A:B joint:A:B's rotation with the translation
solved again from the prior depths; pnp: PnP's step alone, runtime: the package's step as it is)
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import cv2
import numpy as np

import undemon.runtime as ud
from undemon.eval.pose_eval import PoseSequence, evaluate_poses
from undemon.formats import read_kitti_poses
from undemon.runtime import geometric
from undemon.runtime.geometric import StepResult, translation_given_rotation

PNP_SOLVE = geometric.solve_step
HUBER_PX = 1.0
ITERATIONS = 8


def _skew(v: np.ndarray) -> np.ndarray:
    """[N, 3, 3] cross-product matrices of v [N, 3]."""
    z = np.zeros(len(v))
    return np.stack([np.stack([z, -v[:, 2], v[:, 1]], 1), np.stack([v[:, 2], z, -v[:, 0]], 1),
                     np.stack([-v[:, 1], v[:, 0], z], 1)], 1)


def refine_joint(rays: np.ndarray, obs: np.ndarray, rho0: np.ndarray, sigma_rho: np.ndarray, R: np.ndarray,
                 t: np.ndarray, f: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(R, t) refined with the inverse depths: rays [N, 3] (normalised, z = 1) in frame t, obs [N, 2]
    normalised image points in frame t+1, rho0 [N] prior inverse depths (1/m), sigma_rho [N] their
    sigmas (1/m), f [2] focal lengths (px) that turn normalised residuals into pixels."""
    rho = rho0.copy()
    for _ in range(ITERATIONS):
        rr = rays @ R.T
        q = rr + rho[:, None] * t
        qz = np.maximum(q[:, 2], 1e-6)
        res = (q[:, :2] / qz[:, None] - obs) * f                      # [N, 2] px
        dpi = np.zeros((len(q), 2, 3))
        dpi[:, 0, 0], dpi[:, 1, 1] = f[0] / qz, f[1] / qz
        dpi[:, 0, 2], dpi[:, 1, 2] = -f[0] * q[:, 0] / qz ** 2, -f[1] * q[:, 1] / qz ** 2
        j_rot = -dpi @ _skew(rr)                                      # [N, 2, 3]
        j_t = dpi * rho[:, None, None]                                # [N, 2, 3]
        j_x = np.concatenate([j_rot, j_t], axis=2)                    # [N, 2, 6]
        j_rho = dpi @ t                                               # [N, 2]
        norm = np.linalg.norm(res, axis=1)
        w = np.where(norm < HUBER_PX, 1.0, HUBER_PX / np.maximum(norm, 1e-12))  # Huber as IRLS weights
        prior = (rho - rho0) / sigma_rho
        h_xx = np.einsum("n,nai,naj->ij", w, j_x, j_x)
        h_xr = np.einsum("n,nai,na->ni", w, j_x, j_rho)               # [N, 6]
        h_rr = w * np.einsum("na,na->n", j_rho, j_rho) + 1.0 / sigma_rho ** 2
        g_x = np.einsum("n,nai,na->i", w, j_x, res)
        g_r = w * np.einsum("na,na->n", j_rho, res) + prior / sigma_rho
        reduced = h_xx - np.einsum("ni,nj->ij", h_xr / h_rr[:, None], h_xr) + 1e-6 * np.eye(6)
        dx = np.linalg.solve(reduced, -(g_x - (h_xr / h_rr[:, None]).T @ g_r))
        drho = -(g_r + h_xr @ dx) / h_rr
        R = cv2.Rodrigues(dx[:3])[0] @ R
        t = t + dx[3:]
        rho = np.maximum(rho + drho, 0.0)
        if np.abs(dx).max() < 1e-7:
            break
    return R, t


def joint_solver(a_px: float, b_rel: float):
    """A ``solve_step`` replacement: PnP's step, then ``refine_joint`` over PnP's inliers and the far
    corners that PnP's motion reprojects within the inlier threshold."""

    def solve(p0, p1, z, K, settings, ransac_px, baseline_m) -> StepResult:
        step = PNP_SOLVE(p0, p1, z, K, settings, ransac_px, baseline_m)
        if step.T is None:
            return step
        fb = K[0, 0] * baseline_m                                     # px m: disparity = fb / depth
        with np.errstate(invalid="ignore", divide="ignore"):
            ok = np.isfinite(z) & (z > settings.min_depth_m)
        rays = np.stack([(p0[:, 0] - K[0, 2]) / K[0, 0], (p0[:, 1] - K[1, 2]) / K[1, 1], np.ones(len(p0))], 1)
        obs = np.stack([(p1[:, 0] - K[0, 2]) / K[0, 0], (p1[:, 1] - K[1, 2]) / K[1, 1]], 1)
        rho0 = np.where(ok, 1.0 / np.where(ok, z, 1.0), 0.0)
        R, t = step.T[:3, :3], step.T[:3, 3]
        q = rays @ R.T + rho0[:, None] * t
        err = np.linalg.norm((q[:, :2] / np.maximum(q[:, 2:], 1e-6) - obs) * K[[0, 1], [0, 1]], axis=1)
        use = ok & (err < ransac_px)
        if use.sum() < settings.min_inliers:
            return step
        sigma = (a_px + b_rel * fb * rho0[use]) / fb                  # 1/m
        R, t = refine_joint(rays[use], obs[use], rho0[use], sigma, R, t, K[[0, 1], [0, 1]])
        T = np.eye(4)
        T[:3, :3], T[:3, 3] = R, t
        return StepResult(T, int(use.sum())) if np.isfinite(T).all() else step

    return solve


def rotation_only_solver(a_px: float, b_rel: float):
    """``joint_solver``'s rotation, the translation solved again with it from the corners' prior depths
    (``translation_given_rotation``, disparity-weighted as the runtime's PnP step), over the same corners."""
    joint = joint_solver(a_px, b_rel)

    def solve(p0, p1, z, K, settings, ransac_px, baseline_m) -> StepResult:
        step = joint(p0, p1, z, K, settings, ransac_px, baseline_m)
        if step.T is None:
            return step
        far = min(settings.max_depth_m, K[0, 0] * baseline_m / settings.min_disparity_px)
        with np.errstate(invalid="ignore"):
            ok = np.isfinite(z) & (z > settings.min_depth_m) & (z < far)
        zs = z[ok].astype(np.float64)
        obj = np.stack([(p0[ok, 0] - K[0, 2]) / K[0, 0] * zs, (p0[ok, 1] - K[1, 2]) / K[1, 1] * zs, zs], axis=1)
        img = p1[ok].astype(np.float64)
        R = step.T[:3, :3]
        seen = (obj @ R.T + step.T[:3, 3])
        err = np.linalg.norm(seen[:, :2] / seen[:, 2:] * K[[0, 1], [0, 1]] + K[[0, 1], [2, 2]] - img, axis=1)
        near = err < 2 * ransac_px
        if near.sum() < settings.min_inliers:
            return step
        T = step.T.copy()
        T[:3, 3] = translation_given_rotation(obj[near], img[near], K, R, settings.disparity_weight)
        return StepResult(T, step.inliers) if np.isfinite(T).all() else step

    return solve


def pnp_only(p0, p1, z, K, settings, ransac_px, baseline_m, width_px=None) -> StepResult:
    """The runtime's PnP step without its refinement (the runtime before this probe)."""
    return PNP_SOLVE(p0, p1, z, K, settings, ransac_px, baseline_m)


def run(model: ud.Model, seq: Path, gt: Path, variant: str) -> dict:
    if variant == "pnp":
        geometric.solve_step = pnp_only
    elif variant != "runtime":  # runtime: geometric.solve_step as the package has it
        kind, a, b = variant.split(":")
        solver = (joint_solver if kind == "joint" else rotation_only_solver)(float(a), float(b))
        geometric.solve_step = lambda *args, width_px=None: solver(*args[:7])
    try:
        poses = model.odometry(seq, method="geometric").poses
    finally:
        geometric.solve_step = PNP_SOLVE
    G = read_kitti_poses(gt)
    return evaluate_poses([PoseSequence(seq.name, G, poses)], snippet=3).per_sequence[seq.name]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("data", type=Path)
    ap.add_argument("--variants", default="pnp,joint:1:0.1")
    ap.add_argument("--sets", default="heldout,heldout-wide,heldout-close")
    args = ap.parse_args()
    model = ud.Model.load()
    print(f"model: {model.describe()}", flush=True)
    print(f"{'set':14} {'drive':5} {'variant':14} {'t_err %':>8} {'r_err':>8} {'ATE snip':>9} {'length x':>9}")
    for set_name in args.sets.split(","):
        means: dict[str, list] = {}
        for seq in sorted((args.data / set_name / "sequences").iterdir()):
            gt = args.data / set_name / "poses" / f"{seq.name}.txt"
            for variant in args.variants.split(","):
                m = run(model, seq, gt, variant)
                row = (m["t_err_pct"], m["r_err_deg_per_100m"], m["ate_snippet_m"], m["length_ratio"])
                means.setdefault(variant, []).append(row)
                print(f"{set_name:14} {seq.name:5} {variant:14} {row[0]:8.2f} {row[1]:8.2f} {row[2]:9.4f} "
                      f"{row[3]:9.3f}", flush=True)
        for variant, rows in means.items():
            r = np.mean(np.array(rows), axis=0)
            print(f"{set_name:14} {'mean':5} {variant:14} {r[0]:8.2f} {r[1]:8.2f} {r[2]:9.4f} {r[3]:9.3f}", flush=True)
    sys.stdout.flush()


if __name__ == "__main__":
    main()
