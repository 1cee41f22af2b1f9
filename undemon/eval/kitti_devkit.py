"""The KITTI odometry devkit's segment errors (``evaluate_odometry.cpp``), in numpy.

For every first frame (every ``step`` frames) and every segment length L (100..800 m of
ground-truth path): the last frame is the first one whose ground-truth path distance
exceeds the first frame's by more than L (strictly); the error pose is
inv(inv(P_f) P_l) @ inv(G_f) G_l; the segment's errors are its rotation angle / L (rad/m)
and its translation norm / L. The sequence errors are the means over all segments; reported
as t_err in % and r_err in deg per 100 m.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from undemon.errors import BadInputError
from undemon.eval.alignment import as_poses, rotation_angle
from undemon.trajectory import step_lengths, trajectory_distances

__all__ = ["DEVKIT_LENGTHS", "step_lengths", "trajectory_distances", "last_frame_from_segment_length",
           "kitti_devkit_segments", "kitti_devkit_errors"]

#: Segment lengths of the devkit in metres.
DEVKIT_LENGTHS: tuple[float, ...] = (100, 200, 300, 400, 500, 600, 700, 800)


def last_frame_from_segment_length(dist: np.ndarray, first_frame: int, length: float) -> int:
    """The first frame i >= first_frame with dist[i] > dist[first_frame] + length, or -1."""
    # dist is non-decreasing, so the first index past the threshold is a binary search away
    i = int(np.searchsorted(dist, dist[first_frame] + length, side="right"))
    return max(i, first_frame) if i < len(dist) else -1


def kitti_devkit_segments(gt: np.ndarray, pred: np.ndarray, lengths: Sequence[float] = DEVKIT_LENGTHS,
                          step: int = 10) -> np.ndarray:
    """[M, 5] rows (first_frame, r_err rad/m, t_err m/m, length m, speed m/s at 10 Hz), one per segment.

    gt, pred: [N, 4, 4] (or [N, 3, 4]) camera-to-world poses of the same frames.
    """
    G = as_poses(gt, "ground-truth poses")
    P = as_poses(pred, "predicted poses")
    if G.shape != P.shape:
        raise BadInputError(f"devkit errors: {G.shape[0]} ground-truth poses but {P.shape[0]} predicted")
    if step < 1:
        raise BadInputError(f"devkit errors: step must be >= 1, got {step}")
    dist = trajectory_distances(G)
    G_inv = np.linalg.inv(G)
    P_inv = np.linalg.inv(P)
    rows: list[tuple[float, float, float, float, float]] = []
    for first in range(0, G.shape[0], step):
        for length in lengths:
            last = last_frame_from_segment_length(dist, first, float(length))
            if last == -1:
                continue
            delta_gt = G_inv[first] @ G[last]
            delta_pred = P_inv[first] @ P[last]
            err = np.linalg.inv(delta_pred) @ delta_gt
            r_err = float(rotation_angle(err[:3, :3]))
            t_err = float(np.linalg.norm(err[:3, 3]))
            speed = float(length) / (0.1 * (last - first + 1))
            rows.append((first, r_err / length, t_err / length, float(length), speed))
    return np.array(rows, dtype=np.float64).reshape(-1, 5)


def kitti_devkit_errors(gt: np.ndarray, pred: np.ndarray, lengths: Sequence[float] = DEVKIT_LENGTHS,
                        step: int = 10) -> tuple[float, float]:
    """(t_err in %, r_err in deg per 100 m) averaged over all segments; (nan, nan) if there are none.

    No segment exists when the ground-truth path is not longer than the shortest length.
    """
    seg = kitti_devkit_segments(gt, pred, lengths, step)
    if seg.shape[0] == 0:
        return float("nan"), float("nan")
    t_err = float(np.mean(seg[:, 2])) * 100.0
    r_err = float(np.mean(seg[:, 1])) * 180.0 / np.pi * 100.0
    return t_err, r_err
