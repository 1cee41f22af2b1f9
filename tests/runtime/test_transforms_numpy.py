"""The runtime's numpy pose maths equals the training code's torch version (undemon.geometry)."""

from __future__ import annotations

import numpy as np
import torch

from undemon.geometry.pose import pose_vec_to_mat as torch_pose_vec_to_mat
from undemon.runtime.transforms import euler_to_matrix, invert_transform, pose_vec_to_mat


def test_matches_torch_and_convention() -> None:
    vec = np.random.default_rng(0).normal(size=(7, 6))
    ours = pose_vec_to_mat(vec)
    theirs = torch_pose_vec_to_mat(torch.from_numpy(vec)).numpy()
    np.testing.assert_allclose(ours, theirs, atol=1e-12)
    # R = Rz @ Ry @ Rx: a pure x rotation by 90 degrees maps y to z
    R = euler_to_matrix(np.array([np.pi / 2, 0.0, 0.0]))
    np.testing.assert_allclose(R @ [0, 1, 0], [0, 0, 1], atol=1e-12)
    rx, ry, rz = 0.3, -0.2, 0.5
    c, s = np.cos, np.sin
    Rx = np.array([[1, 0, 0], [0, c(rx), -s(rx)], [0, s(rx), c(rx)]])
    Ry = np.array([[c(ry), 0, s(ry)], [0, 1, 0], [-s(ry), 0, c(ry)]])
    Rz = np.array([[c(rz), -s(rz), 0], [s(rz), c(rz), 0], [0, 0, 1]])
    np.testing.assert_allclose(euler_to_matrix(np.array([rx, ry, rz])), Rz @ Ry @ Rx, atol=1e-12)


def test_inverse() -> None:
    T = pose_vec_to_mat(np.random.default_rng(1).normal(size=(5, 6)))
    np.testing.assert_allclose(invert_transform(T) @ T, np.tile(np.eye(4), (5, 1, 1)), atol=1e-12)
