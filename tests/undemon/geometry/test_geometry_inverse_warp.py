import math

import pytest
import torch

from undemon.errors import BadInputError
from undemon.geometry import inverse_warp, pose_vec_to_mat, render_plane

H, W = 48, 96
FX = 60.0
PLANE_Z = 8.0


def _k(b=1, dtype=torch.float64):
    K = torch.tensor([[FX, 0.0, (W - 1) / 2], [0.0, FX * 1.05, (H - 1) / 2 + 1.3], [0.0, 0.0, 1.0]],
                     dtype=dtype)
    return K.expand(b, 3, 3).clone()


def _smooth_texture(X, Y):
    """Wavelengths >= ~70 px at 8 m, so bilinear interpolation error stays below 1e-3."""
    tau = 2 * math.pi
    return torch.stack([0.5 + 0.2 * torch.sin(tau * X / 10.0) + 0.2 * torch.cos(tau * Y / 9.0),
                        0.5 + 0.3 * torch.sin(tau * (X + Y) / 12.0 + 1.0),
                        0.5 + 0.3 * torch.cos(tau * (X - 0.5 * Y) / 11.0)], dim=1)


def test_identity_pose_reproduces_source_for_any_depth():
    b = 2
    src = torch.rand(b, 3, H, W)
    depth = torch.rand(b, 1, H, W) * 50 + 0.5
    eye = torch.eye(4).expand(b, 4, 4)
    warped, valid = inverse_warp(src, depth, eye, _k(b, torch.float32))
    # float32 round trip K (K^-1 p z) / z: ~1e-5 px, times a random texture's pixel steps
    torch.testing.assert_close(warped, src, atol=1e-4, rtol=0)
    assert bool(torch.all(valid == 1))


@pytest.mark.parametrize("vec", [
    [0.4, -0.2, 0.6, 0.0, 0.0, 0.0],        # translation only
    [0.3, 0.1, -0.5, 0.01, -0.03, 0.02],    # translation and rotation
])
def test_rendered_plane_source_view_is_reproduced(vec):
    K = _k()
    T_t_to_s = pose_vec_to_mat(torch.tensor([vec], dtype=torch.float64))
    target_pose = torch.eye(4, dtype=torch.float64)[None]       # camera t = world
    source_pose = torch.linalg.inv(T_t_to_s)                    # camera s to world
    target, depth_t = render_plane(_smooth_texture, K, target_pose, H, W, PLANE_Z)
    source, _ = render_plane(_smooth_texture, K, source_pose, H, W, PLANE_Z)
    torch.testing.assert_close(depth_t, torch.full_like(depth_t, PLANE_Z))
    warped, valid = inverse_warp(source.float(), depth_t.float(), T_t_to_s.float(), K.float())
    assert valid.mean() > 0.8
    err = ((warped - target.float()).abs() * valid).amax()
    assert err < 1e-3
    # a wrong pose (inverse direction) does not reproduce the target
    wrong, valid_w = inverse_warp(source.float(), depth_t.float(), source_pose.float(), K.float())
    assert ((wrong - target.float()).abs() * valid_w).amax() > 1e-2


def test_valid_mask_marks_pixels_projecting_outside():
    # X_s = X_t + (0.7, 0, 0): u_s = u + FX * 0.7 / 8 = u + 5.25 px
    T = pose_vec_to_mat(torch.tensor([[0.7, 0.0, 0.0, 0.0, 0.0, 0.0]]))
    depth = torch.full((1, 1, H, W), PLANE_Z)
    _, valid = inverse_warp(torch.rand(1, 3, H, W), depth, T, _k(1, torch.float32))
    expected = torch.zeros(1, 1, H, W)
    expected[..., : W - 6] = 1.0  # u + 5.25 <= W - 1
    torch.testing.assert_close(valid, expected)


def test_points_behind_the_source_camera_are_invalid():
    T = pose_vec_to_mat(torch.tensor([[0.0, 0.0, -2 * PLANE_Z, 0.0, 0.0, 0.0]]))
    depth = torch.full((1, 1, H, W), PLANE_Z)
    warped, valid = inverse_warp(torch.rand(1, 3, H, W), depth, T, _k(1, torch.float32))
    assert bool(torch.all(valid == 0)) and torch.isfinite(warped).all()


def test_gradients_reach_depth_pose_and_source():
    K = _k()
    source, _ = render_plane(_smooth_texture, K, torch.eye(4, dtype=torch.float64)[None], H, W,
                             PLANE_Z)
    src = source.float().requires_grad_()
    depth = torch.full((1, 1, H, W), PLANE_Z, requires_grad=True)
    vec = torch.tensor([[0.2, 0.1, 0.3, 0.01, 0.02, -0.01]], requires_grad=True)
    warped, valid = inverse_warp(src, depth, pose_vec_to_mat(vec), K.float())
    (warped * valid).sum().backward()
    for g in (src.grad, depth.grad, vec.grad):
        assert torch.isfinite(g).all() and g.abs().sum() > 0
    assert bool(torch.all(vec.grad != 0))


def test_gradcheck_depth_and_pose():
    g = torch.Generator().manual_seed(0)
    src = torch.rand(1, 2, 5, 6, generator=g, dtype=torch.float64)
    K = torch.tensor([[[4.0, 0.0, 2.5], [0.0, 4.0, 2.0], [0.0, 0.0, 1.0]]], dtype=torch.float64)
    depth = (torch.rand(1, 1, 5, 6, generator=g, dtype=torch.float64) + 2).requires_grad_()
    vec = torch.tensor([[0.05, -0.03, 0.1, 0.02, -0.01, 0.03]], dtype=torch.float64,
                       requires_grad=True)

    def fn(d, v):
        warped, valid = inverse_warp(src, d, pose_vec_to_mat(v), K)
        return warped * valid

    assert torch.autograd.gradcheck(fn, (depth, vec), eps=1e-6, atol=1e-5)


def test_shapes_checked():
    with pytest.raises(BadInputError, match="inverse_warp: T_t_to_s"):
        inverse_warp(torch.rand(2, 3, H, W), torch.ones(2, 1, H, W), torch.eye(4)[None], _k(2))
    with pytest.raises(BadInputError, match="inverse_warp: depth_t"):
        inverse_warp(torch.rand(2, 3, H, W), torch.ones(2, 1, H, 3), torch.eye(4).expand(2, 4, 4),
                     _k(2))
