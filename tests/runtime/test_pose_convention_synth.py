"""The runtime's pose convention agrees with the training warp and with KITTI pose files.

On a synthetic drive with exact depth and poses: T_{t->s} = inv(C_s) @ C_t makes
``undemon.geometry.inverse_warp`` rebuild frame t from frame s, the inverse transform does not;
and the runtime's ``Odometry``, fed exactly those warp-verified transforms as a pose network's
answers, chains them back into the drive's camera-to-world poses.
"""

from __future__ import annotations

import numpy as np
import torch

from undemon.data.synth import make_sequence
from undemon.geometry.warp import inverse_warp
from undemon.runtime.odometry import chain_trajectory
from undemon.runtime.transforms import invert_transform
from undemon.snippet import source_indices, target_index


def _photometric_error(src: np.ndarray, tgt: np.ndarray, depth: np.ndarray, T: np.ndarray, K: np.ndarray) -> float:
    to_t = lambda a: torch.from_numpy(np.ascontiguousarray(a)).float()  # noqa: E731
    warped, valid = inverse_warp(to_t(src.transpose(2, 0, 1)[None] / 255.0), to_t(depth[None, None]),
                                 to_t(T[None]), to_t(K[None]))
    err = (warped - to_t(tgt.transpose(2, 0, 1)[None] / 255.0)).abs().mean(1, keepdim=True)
    assert valid.mean() > 0.3
    return float((err * valid).sum() / valid.sum())


def test_relative_pose_convention_matches_the_training_warp() -> None:
    seq = make_sequence(seed=1, index=0, frames=3, height=96, width=192)
    f0, f1 = seq.render(1), seq.render(2)
    C = seq.trajectory.poses
    depth = np.where(np.isfinite(f0.depth), f0.depth, 1e4).astype(np.float32)  # sky: far away
    T_t_to_s = invert_transform(C[2]) @ C[1]  # t = 1, s = 2
    assert T_t_to_s[2, 3] < -0.3  # driving forward: points come closer to the later camera
    good = _photometric_error(f1.left, f0.left, depth, T_t_to_s, seq.camera.matrix)
    bad = _photometric_error(f1.left, f0.left, depth, invert_transform(T_t_to_s), seq.camera.matrix)
    assert good < 0.5 * bad, (good, bad)


class _WarpVerifiedPoses:
    """A pose source answering a window with T_{target->source} = inv(C_s) @ C_t, the transform the
    warp test above accepts (and not its inverse)."""

    def __init__(self, C: np.ndarray, snippet: int) -> None:
        self.C, self.snippet, self.target_index = C, snippet, target_index(snippet)

    def prepare(self, frame: int) -> int:
        return frame

    def relative_poses(self, window: list[int]) -> np.ndarray:
        t = window[self.target_index]
        return np.array([invert_transform(self.C[window[j]]) @ self.C[t]
                         for j in source_indices(self.snippet)])


def test_odometry_chains_the_warp_convention_into_the_drive() -> None:
    seq = make_sequence(seed=1, index=0, frames=7, height=96, width=192)
    C = seq.trajectory.poses
    C_rel = np.linalg.inv(C[0]) @ C  # the odometry's world is camera 0
    for snippet in (2, 3, 5):
        poses = np.array(list(chain_trajectory(_WarpVerifiedPoses(C_rel, snippet), range(len(C)))))
        np.testing.assert_allclose(poses, C_rel, atol=1e-9)
        assert poses[-1, 2, 3] > 1.0  # it drove forward (z), so the check is not about identities
