"""Trajectory metrics: snippet ATE (SfMLearner protocol), full ATE with Umeyama alignment, RPE,
and the KITTI devkit errors, for camera-to-world poses [N, 4, 4] in metres (KITTI pose files).

Both trajectories must list the same frames in the same order.

Snippet ATE comes in two forms. ``snippet_ate`` (``ate_snippet_m``) cuts n-frame windows out of
the *chained* predicted trajectory, so every window carries the chaining's choices (which
window's estimate each frame pair comes from). ``snippet_ate_windows`` (``ate_snippet_sfm_m``)
is SfMLearner's form: each window is scored with the pose network's own prediction for that
window (``windows_from_relative`` turns the network's T_{target->source} into poses relative to
the window's first frame). The two agree for n = 2 and differ for n >= 3.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from undemon.errors import BadInputError
from undemon.eval.alignment import as_poses, rotation_angle, umeyama
from undemon.eval.kitti_devkit import DEVKIT_LENGTHS, kitti_devkit_errors, step_lengths
from undemon.trajectory import path_length
from undemon.wording import counted

__all__ = ["POSE_METRIC_KEYS", "MOTION_KEYS", "SFM_SNIPPET_KEYS", "snippet_ate", "snippet_rotation_error",
           "snippet_ate_windows", "snippet_rotation_error_windows", "windows_from_relative", "umeyama", "ate_rmse",
           "rpe", "kitti_devkit_errors", "step_correlation", "length_correlation", "evaluate_trajectory", "path_length",
           "ground_truth_comparison", "speed_variation", "NEARLY_CONSTANT_SPEED"]

#: The keys of :func:`evaluate_trajectory` that hold numbers, in table order.
POSE_METRIC_KEYS: tuple[str, ...] = ("ate_snippet_m", "re_snippet_rad", "ate_se3_rmse_m", "ate_sim3_rmse_m",
                                     "rpe_trans_rmse_m", "rpe_rot_rmse_deg", "t_err_pct",
                                     "r_err_deg_per_100m")
#: Keys of :func:`evaluate_trajectory` that say how the motion follows the truth (1 = exactly).
MOTION_KEYS: tuple[str, ...] = ("step_corr", "length_ratio")
#: The keys :func:`evaluate_trajectory` adds when given the network's per-window predictions.
SFM_SNIPPET_KEYS: tuple[str, ...] = ("ate_snippet_sfm_m", "re_snippet_sfm_rad")
#: A ground truth whose steps vary by less than this fraction of their mean (std / mean) drives at
#: a nearly constant speed: a prediction's own step noise is then as large as what there is to
#: follow, and the step correlation says little.
NEARLY_CONSTANT_SPEED = 0.05


def _pair(gt: np.ndarray, pred: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    G = as_poses(gt, "ground-truth poses")
    P = as_poses(pred, "predicted poses")
    if G.shape[0] != P.shape[0]:
        raise BadInputError(f"{G.shape[0]} ground-truth poses but {P.shape[0]} predicted poses")
    return G, P


def _snippet_relative(poses: np.ndarray, n: int) -> np.ndarray:
    """[S, n, 4, 4]: the poses of each n-frame window relative to the window's first frame."""
    windows = np.lib.stride_tricks.sliding_window_view(poses, n, axis=0)  # [S, 4, 4, n]
    windows = np.moveaxis(windows, -1, 1)  # [S, n, 4, 4]
    return np.linalg.inv(windows[:, :1]) @ windows


def _check_snippet(num: int, n: int) -> None:
    if n < 2:
        raise BadInputError(f"snippet length must be >= 2, got {n}")
    if num < n:
        raise BadInputError(f"trajectory has {num} poses, fewer than the snippet length {n}")


def _windows_ate(g: np.ndarray, p: np.ndarray, scale_align: bool) -> float:
    """Mean over windows of sqrt(sum_j ||t_gt_j - s t_pred_j||^2) / n; g, p: [S, n, 3] positions."""
    if scale_align:
        num = np.sum(g * p, axis=(1, 2))
        den = np.sum(p * p, axis=(1, 2))
        s = np.where(den > 0, num / np.where(den > 0, den, 1.0), 1.0)
        p = p * s[:, None, None]
    return float(np.mean(np.sqrt(np.sum((g - p) ** 2, axis=(1, 2))) / g.shape[1]))


def _windows_rotation_error(rg: np.ndarray, rp: np.ndarray) -> float:
    """Mean over windows of sum_j angle(R_gt_j R_pred_j^T) / n; rg, rp: [S, n, 3, 3]."""
    ang = rotation_angle(rg @ np.swapaxes(rp, -1, -2))  # [S, n]
    return float(np.mean(np.sum(ang, axis=1) / rg.shape[1]))


def snippet_ate(gt_poses: np.ndarray, pred_poses: np.ndarray, n: int = 5, scale_align: bool = False) -> float:
    """Mean ATE in metres over all n-frame windows of the chained trajectories (every start frame, stride 1).

    In each window both trajectories are taken relative to the window's first frame; the
    error is sqrt(sum_j ||t_gt_j - s t_pred_j||^2) / n, with s = 1, or with ``scale_align`` the
    SfMLearner least-squares scale s = sum(t_gt . t_pred) / sum(||t_pred||^2).
    """
    G, P = _pair(gt_poses, pred_poses)
    _check_snippet(G.shape[0], n)
    return _windows_ate(_snippet_relative(G, n)[:, :, :3, 3], _snippet_relative(P, n)[:, :, :3, 3], scale_align)


def snippet_rotation_error(gt_poses: np.ndarray, pred_poses: np.ndarray, n: int = 5) -> float:
    """Mean rotation error in radians over the n-frame windows of the chained trajectories
    (the "r_ate" of SfMLearner-style tables).

    Per window: sum_j angle(R_gt_j @ R_pred_j^T) / n with poses relative to the first frame.
    """
    G, P = _pair(gt_poses, pred_poses)
    _check_snippet(G.shape[0], n)
    return _windows_rotation_error(_snippet_relative(G, n)[:, :, :3, :3], _snippet_relative(P, n)[:, :, :3, :3])


def windows_from_relative(relative: np.ndarray, target: int) -> np.ndarray:
    """[S, n, 4, 4] poses relative to each window's first frame from the network's outputs.

    relative: [S, n-1, 4, 4] T_{target->source} of each window (sources in time order, as the
    pose network returns them); target: the window's target index c. Pose j of a window is
    T_{c->0} @ inv(T_{c->j}) (camera j to camera 0), so pose 0 is the identity.
    """
    rel = np.asarray(relative, dtype=np.float64)
    if rel.ndim != 4 or rel.shape[2:] != (4, 4):
        raise BadInputError(f"window predictions must be [S, n-1, 4, 4], got {rel.shape}")
    n = rel.shape[1] + 1
    if not 0 <= target < n:
        raise BadInputError(f"target index {target} outside a {n}-frame window")
    T = np.concatenate([rel[:, :target], np.tile(np.eye(4), (rel.shape[0], 1, 1, 1)), rel[:, target:]], axis=1)
    return T[:, :1] @ np.linalg.inv(T)  # T_{c->0} @ inv(T_{c->j})


def _check_windows(G: np.ndarray, windows: np.ndarray) -> np.ndarray:
    W = np.asarray(windows, dtype=np.float64)
    if W.ndim != 4 or W.shape[2:] != (4, 4):
        raise BadInputError(f"window poses must be [S, n, 4, 4], got {W.shape}")
    _check_snippet(G.shape[0], W.shape[1])
    if W.shape[0] != G.shape[0] - W.shape[1] + 1:
        raise BadInputError(f"{W.shape[0]} windows of {W.shape[1]} frames, but {G.shape[0]} ground-truth poses "
                            f"have {G.shape[0] - W.shape[1] + 1} (one per start frame)")
    return W


def snippet_ate_windows(gt_poses: np.ndarray, windows: np.ndarray, scale_align: bool = False) -> float:
    """SfMLearner's snippet ATE (metres): window k (frames k..k+n-1) scored with its own prediction.

    windows: [N-n+1, n, 4, 4] predicted poses of each window relative to its first frame
    (``windows_from_relative``); the error per window is that of :func:`snippet_ate`.
    """
    G = as_poses(gt_poses, "ground-truth poses")
    W = _check_windows(G, windows)
    return _windows_ate(_snippet_relative(G, W.shape[1])[:, :, :3, 3], W[:, :, :3, 3], scale_align)


def snippet_rotation_error_windows(gt_poses: np.ndarray, windows: np.ndarray) -> float:
    """SfMLearner-form rotation error (radians) of per-window predictions (see ``snippet_ate_windows``)."""
    G = as_poses(gt_poses, "ground-truth poses")
    W = _check_windows(G, windows)
    return _windows_rotation_error(_snippet_relative(G, W.shape[1])[:, :, :3, :3], W[:, :, :3, :3])


def ate_rmse(gt: np.ndarray, pred: np.ndarray, mode: str = "se3") -> float:
    """RMSE in metres of camera positions after aligning pred to gt over the whole trajectory.

    mode: "se3" (rotation + translation, Umeyama), "sim3" (also scale) or "none" (positions as given).
    """
    G, P = _pair(gt, pred)
    g = G[:, :3, 3]
    p = P[:, :3, 3]
    if mode in ("se3", "sim3"):
        R, t, s = umeyama(p, g, with_scale=(mode == "sim3"))
        p = s * p @ R.T + t
    elif mode != "none":
        raise BadInputError(f"unknown ATE alignment {mode!r}: use se3, sim3 or none")
    return float(np.sqrt(np.mean(np.sum((g - p) ** 2, axis=1))))


def rpe(gt: np.ndarray, pred: np.ndarray, delta: int = 1) -> tuple[float, float]:
    """Relative pose error over frame pairs (i, i + delta): (translation RMSE m, rotation RMSE deg).

    E_i = inv(inv(G_i) G_{i+d}) @ inv(P_i) P_{i+d}; translation error ||t(E_i)||, rotation
    error angle(R(E_i)).
    """
    G, P = _pair(gt, pred)
    if delta < 1 or delta >= G.shape[0]:
        raise BadInputError(f"RPE: delta must be in 1..{G.shape[0] - 1}, got {delta}")
    rel_g = np.linalg.inv(G[:-delta]) @ G[delta:]
    rel_p = np.linalg.inv(P[:-delta]) @ P[delta:]
    E = np.linalg.inv(rel_g) @ rel_p
    trans = np.linalg.norm(E[:, :3, 3], axis=1)
    rot = np.degrees(rotation_angle(E[:, :3, :3]))
    return float(np.sqrt(np.mean(trans ** 2))), float(np.sqrt(np.mean(rot ** 2)))


def step_correlation(gt: np.ndarray, pred: np.ndarray) -> float:
    """Pearson correlation of the per-frame step lengths (metres, frame i to i+1) of two [N, 4, 4]
    trajectories: 1 when the prediction follows every speed change, ~0 for a constant speed.
    NaN when either has constant steps (e.g. standing still) or N < 3."""
    G, P = _pair(gt, pred)
    return length_correlation(step_lengths(G), step_lengths(P))


def speed_variation(poses: np.ndarray) -> float:
    """std / mean of the per-frame step lengths of [N, 4, 4] poses (a fraction; 0.05 = the
    speed varies by 5%); NaN for fewer than 2 steps or a trajectory that stands still."""
    steps = step_lengths(np.asarray(poses, np.float64))
    if len(steps) < 2 or steps.mean() <= 0:
        return float("nan")
    return float(steps.std() / steps.mean())


def length_correlation(a: np.ndarray, b: np.ndarray) -> float:
    """Pearson correlation of two [N] step lengths (metres); NaN when N < 2 or either is constant
    (to a micrometre, a file's rounding): constant steps follow nothing."""
    a, b = np.asarray(a, np.float64).ravel(), np.asarray(b, np.float64).ravel()
    if a.shape != b.shape:
        raise BadInputError(f"step lengths: {a.size} against {b.size}")
    if len(a) < 2 or a.std() <= 1e-6 * (1 + abs(a.mean())) or b.std() <= 1e-6 * (1 + abs(b.mean())):
        return float("nan")
    return float(np.corrcoef(a, b)[0, 1])


def ground_truth_comparison(gt: np.ndarray, pred: np.ndarray, gt_name: str = "ground truth",
                            pred_name: str = "prediction") -> dict[str, float]:
    """How a trajectory follows its ground truth, for a one-line summary (``undemon-infer odometry --gt``).

    gt, pred: [N, 4, 4] camera-to-world poses of the same N >= 2 frames (BadInputError
    otherwise, naming ``gt_name`` and ``pred_name``). Returns frames, gt_length_m, length_m,
    length_ratio (NaN for a ground truth that stands still), step_corr (:func:`step_correlation`),
    gt_speed_variation (:func:`speed_variation` of the ground truth) and ate_se3_rmse_m.
    """
    G, P = as_poses(gt, gt_name), as_poses(pred, pred_name)
    if G.shape[0] != P.shape[0]:
        raise BadInputError(f"{gt_name}: {counted(G.shape[0], 'pose')}, but {pred_name} has "
                            f"{counted(P.shape[0], 'frame')} "
                            "(the ground truth must list the same frames)")
    if G.shape[0] < 2:
        raise BadInputError(f"{gt_name}: {G.shape[0]} pose, need at least 2 to compare a trajectory")
    gt_len, pred_len = path_length(G), path_length(P)
    return {"frames": float(G.shape[0]), "gt_length_m": gt_len, "length_m": pred_len,
            "length_ratio": pred_len / gt_len if gt_len > 0 else float("nan"),
            "step_corr": step_correlation(G, P), "gt_speed_variation": speed_variation(G),
            "ate_se3_rmse_m": ate_rmse(G, P, "se3")}


def evaluate_trajectory(gt: np.ndarray, pred: np.ndarray, snippet: int = 3,
                        scale_align: bool = False, windows: np.ndarray | None = None) -> dict[str, Any]:
    """All pose metrics of one sequence.

    Returns the float keys of :data:`POSE_METRIC_KEYS` (ate_snippet_m, re_snippet_rad,
    ate_se3_rmse_m, ate_sim3_rmse_m, rpe_trans_rmse_m, rpe_rot_rmse_deg [delta 1], t_err_pct,
    r_err_deg_per_100m, step_corr [``step_correlation``], length_ratio = predicted / true path
    length) plus num_frames, length_m (ground-truth path), snippet, scale_align and
    notes (list of str). The devkit errors are NaN, with a note, when the ground-truth path is
    not longer than 100 m. With ``windows`` (the network's per-window predictions, see
    :func:`snippet_ate_windows`; their length must be ``snippet``) also the SfMLearner-form
    ``ate_snippet_sfm_m`` and ``re_snippet_sfm_rad``.
    """
    G, P = _pair(gt, pred)
    length = path_length(G)
    notes: list[str] = []
    t_err, r_err = kitti_devkit_errors(G, P)
    if math.isnan(t_err):
        notes.append(f"trajectory is {length:.1f} m long, not longer than {DEVKIT_LENGTHS[0]:.0f} m: "
                     "no KITTI devkit segment, t_err / r_err are NaN")
    variation = speed_variation(G)
    if variation < NEARLY_CONSTANT_SPEED:
        notes.append(f"the ground truth's speed varies by only {100 * variation:.1f}% (std / mean of its steps): "
                     "the step correlation says little")
    rpe_t, rpe_r = rpe(G, P, 1)
    extra: dict[str, Any] = {}
    if windows is not None:
        if np.asarray(windows).shape[1:2] != (snippet,):
            raise BadInputError(f"window predictions of {np.asarray(windows).shape[1]} frames for {snippet}-frame "
                                "snippets: the SfMLearner form needs --snippet equal to the pose model's snippet")
        extra = {"ate_snippet_sfm_m": snippet_ate_windows(G, windows, scale_align),
                 "re_snippet_sfm_rad": snippet_rotation_error_windows(G, windows)}
    return {
        "ate_snippet_m": snippet_ate(G, P, snippet, scale_align),
        "re_snippet_rad": snippet_rotation_error(G, P, snippet),
        "ate_se3_rmse_m": ate_rmse(G, P, "se3"),
        "ate_sim3_rmse_m": ate_rmse(G, P, "sim3"),
        "rpe_trans_rmse_m": rpe_t,
        "rpe_rot_rmse_deg": rpe_r,
        "t_err_pct": t_err,
        "r_err_deg_per_100m": r_err,
        "step_corr": step_correlation(G, P),
        "length_ratio": path_length(P) / length if length > 0 else float("nan"),
        **extra,
        "num_frames": int(G.shape[0]),
        "length_m": length,
        "snippet": int(snippet),
        "scale_align": bool(scale_align),
        "notes": notes,
    }
