import math

import numpy as np
import pytest
import torch

from undemon.errors import BadInputError
from undemon.geometry import euler_to_matrix, mat_to_pose_vec, matrix_to_euler, pose_vec_to_mat


def _np_rotation(rx, ry, rz):
    """Rz @ Ry @ Rx built by hand, independent of the library."""
    Rx = np.array([[1, 0, 0], [0, math.cos(rx), -math.sin(rx)], [0, math.sin(rx), math.cos(rx)]])
    Ry = np.array([[math.cos(ry), 0, math.sin(ry)], [0, 1, 0], [-math.sin(ry), 0, math.cos(ry)]])
    Rz = np.array([[math.cos(rz), -math.sin(rz), 0], [math.sin(rz), math.cos(rz), 0], [0, 0, 1]])
    return Rz @ Ry @ Rx


def _random_vecs(n, seed=0):
    g = torch.Generator().manual_seed(seed)
    vec = torch.empty(n, 6, dtype=torch.float64)
    vec[:, :3] = torch.randn(n, 3, generator=g, dtype=torch.float64) * 2.0
    vec[:, 3] = (torch.rand(n, generator=g, dtype=torch.float64) * 2 - 1) * 3.1
    vec[:, 4] = (torch.rand(n, generator=g, dtype=torch.float64) * 2 - 1) * 1.5
    vec[:, 5] = (torch.rand(n, generator=g, dtype=torch.float64) * 2 - 1) * 3.1
    return vec


def test_matrix_matches_numpy_rz_ry_rx_and_transforms_points():
    vecs = _random_vecs(16)
    T = pose_vec_to_mat(vecs)
    assert T.shape == (16, 4, 4)
    pts = np.random.default_rng(1).normal(size=(3, 5))
    for v, Ti in zip(vecs.numpy(), T.numpy()):
        R = _np_rotation(*v[3:])
        np.testing.assert_allclose(Ti[:3, :3], R, atol=1e-12)
        np.testing.assert_allclose(Ti[:3, 3], v[:3], atol=1e-12)
        np.testing.assert_allclose(Ti[3], [0, 0, 0, 1])
        # T p = R p + t
        homog = np.vstack([pts, np.ones((1, 5))])
        np.testing.assert_allclose((Ti @ homog)[:3], R @ pts + v[:3, None], atol=1e-12)


def test_composition_matches_numpy():
    a, b = _random_vecs(2, seed=3)
    Ta, Tb = pose_vec_to_mat(a), pose_vec_to_mat(b)
    np_a = np.eye(4)
    np_a[:3, :3], np_a[:3, 3] = _np_rotation(*a[3:].numpy()), a[:3].numpy()
    np_b = np.eye(4)
    np_b[:3, :3], np_b[:3, 3] = _np_rotation(*b[3:].numpy()), b[:3].numpy()
    np.testing.assert_allclose((Ta @ Tb).numpy(), np_a @ np_b, atol=1e-12)


def test_single_axis_rotations_have_right_handed_sign():
    q = math.pi / 2
    # Rz(90 deg) maps x to y; Ry(90 deg) maps z to x; Rx(90 deg) maps y to z
    Rz = euler_to_matrix(torch.tensor([0.0, 0.0, q], dtype=torch.float64))
    Ry = euler_to_matrix(torch.tensor([0.0, q, 0.0], dtype=torch.float64))
    Rx = euler_to_matrix(torch.tensor([q, 0.0, 0.0], dtype=torch.float64))
    e = torch.eye(3, dtype=torch.float64)
    torch.testing.assert_close(Rz @ e[0], e[1])
    torch.testing.assert_close(Ry @ e[2], e[0])
    torch.testing.assert_close(Rx @ e[1], e[2])


def test_round_trips():
    vecs = _random_vecs(64, seed=5)
    torch.testing.assert_close(mat_to_pose_vec(pose_vec_to_mat(vecs)), vecs, atol=1e-10, rtol=0)
    R = euler_to_matrix(vecs[:, 3:])
    torch.testing.assert_close(euler_to_matrix(matrix_to_euler(R)), R, atol=1e-12, rtol=0)
    eye = R @ R.transpose(-1, -2)
    torch.testing.assert_close(eye, torch.eye(3, dtype=torch.float64).expand(64, 3, 3))
    torch.testing.assert_close(torch.linalg.det(R), torch.ones(64, dtype=torch.float64))


def test_batched_leading_dims_and_gradients():
    vec = (torch.randn(2, 3, 6) * 0.1).requires_grad_()
    T = pose_vec_to_mat(vec)
    assert T.shape == (2, 3, 4, 4)
    (T[..., :3, :] ** 2).sum().backward()
    assert vec.grad is not None and bool(torch.all(vec.grad[..., :3] != 0))


def test_bad_shapes():
    with pytest.raises(BadInputError, match="pose_vec_to_mat"):
        pose_vec_to_mat(torch.zeros(2, 5))
    with pytest.raises(BadInputError, match="matrix_to_euler"):
        matrix_to_euler(torch.zeros(2, 4, 4))
