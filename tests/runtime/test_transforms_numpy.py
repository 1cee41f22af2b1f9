"""The runtime's numpy pose maths equals the training code's torch version (undemon.geometry)."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from undemon.errors import BadInputError
from undemon.geometry.pose import pose_vec_to_mat as torch_pose_vec_to_mat
from undemon.runtime.transforms import (
    euler_to_matrix,
    invert_transform,
    mean_transform,
    mirror_transform,
    pose_vec_to_mat,
)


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


def test_mean_of_two_transforms_is_the_midpoint() -> None:
    """Turns of 10 and 30 degrees about y average to 20 degrees; translations to their mean."""
    a = pose_vec_to_mat(np.array([1.0, 0.0, 0.0, 0.0, np.radians(10), 0.0]))
    b = pose_vec_to_mat(np.array([0.0, 0.0, 2.0, 0.0, np.radians(30), 0.0]))
    np.testing.assert_allclose(mean_transform(np.stack([a, b])),
                               pose_vec_to_mat(np.array([0.5, 0.0, 1.0, 0.0, np.radians(20), 0.0])), atol=1e-12)
    np.testing.assert_allclose(mean_transform(a[None]), a, atol=1e-12)


def test_mean_is_a_rotation_between_its_inputs() -> None:
    rng = np.random.default_rng(2)
    for _ in range(20):
        a, b = pose_vec_to_mat(rng.normal(scale=0.3, size=(2, 6)))
        m = mean_transform(np.stack([a, b]))
        r = m[:3, :3]
        np.testing.assert_allclose(r.T @ r, np.eye(3), atol=1e-12)
        assert np.linalg.det(r) > 0
        # the midpoint: equally far (in angle) from both, half the angle between them
        angle = lambda x, y: np.arccos(np.clip((np.trace(x.T @ y) - 1) / 2, -1, 1))  # noqa: E731
        full = angle(a[:3, :3], b[:3, :3])
        np.testing.assert_allclose([angle(a[:3, :3], r), angle(r, b[:3, :3])], [full / 2, full / 2], atol=1e-9)
    with pytest.raises(BadInputError):
        mean_transform(np.zeros((0, 4, 4)))


def test_mirror_flips_tx_ry_rz() -> None:
    vec = np.array([0.3, -0.1, 1.2, 0.02, 0.05, -0.03])
    mirrored = vec * [-1, 1, 1, 1, -1, -1]
    np.testing.assert_allclose(mirror_transform(pose_vec_to_mat(vec)), pose_vec_to_mat(mirrored), atol=1e-12)
    T = pose_vec_to_mat(vec)
    np.testing.assert_allclose(mirror_transform(mirror_transform(T)), T, atol=1e-15)
