"""Path lengths of camera trajectories ([N, 4, 4] camera-to-world poses, metres), in numpy.

One place for what the runtime reports (``path length``) and the metrics build on
(``undemon.eval.kitti_devkit``'s segment lengths).
"""

from __future__ import annotations

import numpy as np

__all__ = ["step_lengths", "trajectory_distances", "path_length"]


def step_lengths(poses: np.ndarray) -> np.ndarray:
    """[N-1] metres the camera moves from frame i to i+1 of [N, 4, 4] poses."""
    return np.linalg.norm(np.diff(np.asarray(poses, dtype=np.float64)[:, :3, 3], axis=0), axis=1)


def trajectory_distances(poses: np.ndarray) -> np.ndarray:
    """[N] cumulative path length in metres along the camera positions of [N, 4, 4] poses."""
    return np.concatenate([[0.0], np.cumsum(step_lengths(poses))])


def path_length(poses: np.ndarray) -> float:
    """Length in metres of the camera path of [N, 4, 4] poses (0 for one frame)."""
    return float(trajectory_distances(poses)[-1])
