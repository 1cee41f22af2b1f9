"""The runtime's pose convention agrees with the training warp and with KITTI pose files.

On a synthetic drive with exact depth and poses: T_{t->s} = inv(C_s) @ C_t, built from the
camera-to-world poses as the odometry chaining assumes (C_{t+1} = C_t @ inv(T_{t->t+1})), makes
``undemon.geometry.inverse_warp`` rebuild frame t from frame s; the inverse transform does not.
"""

from __future__ import annotations

import numpy as np
import torch

from undemon.data.synth import make_sequence
from undemon.geometry.warp import inverse_warp
from undemon.runtime.transforms import invert_transform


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
    # chaining the true relative pose reproduces the next camera-to-world pose
    np.testing.assert_allclose(C[1] @ invert_transform(T_t_to_s), C[2], atol=1e-9)
