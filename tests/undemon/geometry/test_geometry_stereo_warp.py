
import pytest
import torch

from undemon.errors import BadInputError
from undemon.geometry import horizontal_warp, reconstruct_left, reconstruct_right, render_plane

H, W = 24, 64


def _texture(X, Y):
    """High-frequency texture: a wrong pixel convention shows up as large errors."""
    return torch.stack([0.5 + 0.4 * torch.sin(7.0 * X + 3.0 * Y),
                        0.5 + 0.4 * torch.cos(5.0 * X - 2.0 * Y),
                        0.5 + 0.4 * torch.sin(3.0 * X * Y + 1.0)], dim=1)


def _stereo_pair(k_px: int, b: int = 2):
    """Left and right views of a fronto-parallel plane whose disparity is exactly k_px pixels."""
    fx, baseline = 40.0, 0.5
    z = fx * baseline / k_px
    K = torch.tensor([[fx, 0.0, (W - 1) / 2], [0.0, fx, (H - 1) / 2], [0.0, 0.0, 1.0]],
                     dtype=torch.float64).expand(b, 3, 3)
    left_pose = torch.eye(4, dtype=torch.float64).expand(b, 4, 4)
    right_pose = left_pose.clone()
    right_pose[:, 0, 3] = baseline  # the right camera sits b metres to the right
    left, _ = render_plane(_texture, K, left_pose, H, W, z)
    right, _ = render_plane(_texture, K, right_pose, H, W, z)
    return left.float(), right.float()


@pytest.mark.parametrize("k", [3, -4, 0])
def test_constant_shift_is_exact(k):
    img = torch.rand(2, 3, H, W)
    out = horizontal_warp(img, torch.full((2, 1, H, W), k / W))
    for x in range(W):
        src = min(max(x + k, 0), W - 1)  # border clamp outside the image
        torch.testing.assert_close(out[..., x], img[..., src], atol=1e-5, rtol=0)


def test_fractional_shift_interpolates_linearly():
    ramp = torch.arange(W, dtype=torch.float32).expand(1, 2, H, W)
    out = horizontal_warp(ramp, torch.full((1, 1, H, W), 0.3 / W))
    torch.testing.assert_close(out[..., :-1], ramp[..., :-1] + 0.3, atol=1e-4, rtol=0)
    torch.testing.assert_close(out[..., -1], ramp[..., -1])  # clamped at the right border


def test_rendered_pair_satisfies_left_x_equals_right_x_minus_k():
    k = 5
    left, right = _stereo_pair(k)
    torch.testing.assert_close(left[..., k:], right[..., :-k], atol=1e-5, rtol=0)
    assert (left - right).abs().mean() > 0.1  # the views do differ


def test_reconstruct_left_and_right_directions():
    k = 5
    left, right = _stereo_pair(k)
    d = torch.full((2, 1, H, W), k / W)
    rec_left = reconstruct_left(right, d)   # right sampled at x - k
    rec_right = reconstruct_right(left, d)  # left sampled at x + k
    torch.testing.assert_close(rec_left[..., k:], left[..., k:], atol=1e-5, rtol=0)
    torch.testing.assert_close(rec_right[..., :-k], right[..., :-k], atol=1e-5, rtol=0)
    # the opposite direction is wrong
    assert (reconstruct_right(right, d) - left)[..., k:-k].abs().mean() > 0.1


def test_gradients_reach_image_and_disparity():
    left, right = _stereo_pair(4, b=1)
    d = torch.full((1, 1, H, W), 3.7 / W, requires_grad=True)
    right = right.clone().requires_grad_()
    (reconstruct_left(right, d) - left).abs().mean().backward()
    assert torch.isfinite(d.grad).all() and d.grad.abs().sum() > 0
    assert right.grad.abs().sum() > 0


def test_offset_shape_checked():
    with pytest.raises(BadInputError, match="horizontal_warp: offset"):
        horizontal_warp(torch.rand(2, 3, H, W), torch.zeros(2, 1, H, W - 1))
