import pytest
import torch

from undemon.errors import BadInputError
from undemon.losses import smoothness_loss, sobel

H, W = 16, 24


def test_constant_disparity_is_the_floor():
    img = torch.rand(2, 3, H, W)
    disp = torch.full((2, 1, H, W), 0.07)
    assert smoothness_loss(disp, img).item() == 0.0
    rho_floor = 2 * 1e-3 ** (2 * 0.45)
    assert smoothness_loss(disp, img, use_charbonnier=True).item() == pytest.approx(rho_floor, rel=1e-5)
    noisy = disp + 0.01 * torch.rand_like(disp)
    assert smoothness_loss(noisy, img).item() > 0.0
    assert smoothness_loss(noisy, img, use_charbonnier=True).item() > rho_floor


def test_ramp_gradient_is_per_pixel():
    a = 0.003  # disparity step per pixel
    disp = (a * torch.arange(W, dtype=torch.float64)).expand(1, 1, H, W)
    flat = torch.full((1, 3, H, W), 0.5, dtype=torch.float64)
    # interior columns: a; the two border columns (replicate padding): a / 2; no y gradient
    expected = a * (W - 1) / W
    assert smoothness_loss(disp, flat).item() == pytest.approx(expected, rel=1e-10)
    gx, gy = sobel(disp)
    torch.testing.assert_close(gx[..., 1:-1], torch.full_like(gx[..., 1:-1], a))
    assert gy.abs().max().item() == 0.0


def test_edge_awareness():
    """A disparity step costs less where the image has an edge at the same place."""
    disp = torch.full((1, 1, H, W), 0.05)
    disp[..., W // 2:] = 0.1
    edge_img = torch.zeros(1, 3, H, W)
    edge_img[..., W // 2:] = 1.0
    flat_img = torch.full((1, 3, H, W), 0.5)
    assert smoothness_loss(disp, edge_img).item() < 0.7 * smoothness_loss(disp, flat_img).item()


def test_gradient_and_shape_check():
    disp = (0.05 + 0.01 * torch.rand(1, 1, H, W)).requires_grad_()
    smoothness_loss(disp, torch.rand(1, 3, H, W)).backward()
    assert disp.grad.abs().sum() > 0
    with pytest.raises(BadInputError, match="smoothness_loss"):
        smoothness_loss(torch.rand(1, 2, H, W), torch.rand(1, 3, H, W))


def test_sobel_matches_convolution_with_sobel_kernels():
    x = torch.rand(2, 3, H, W, dtype=torch.float64)
    kx = torch.tensor([[-1.0, 0.0, 1.0], [-2.0, 0.0, 2.0], [-1.0, 0.0, 1.0]], dtype=torch.float64) / 8
    padded = torch.nn.functional.pad(x, (1, 1, 1, 1), mode="replicate")
    ref_x = torch.nn.functional.conv2d(padded, kx.expand(3, 1, 3, 3), groups=3)
    ref_y = torch.nn.functional.conv2d(padded, kx.t().expand(3, 1, 3, 3), groups=3)
    gx, gy = sobel(x)
    torch.testing.assert_close(gx, ref_x)
    torch.testing.assert_close(gy, ref_y)
