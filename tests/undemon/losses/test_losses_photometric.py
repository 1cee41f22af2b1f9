import numpy as np
import pytest
import torch

from undemon.errors import BadInputError
from undemon.losses import appearance_loss, appearance_map, charbonnier, ssim

EPS, A = 1e-3, 0.45


def test_charbonnier_values():
    x = torch.tensor([0.0, 1e-3, 0.5, -0.5, 10.0], dtype=torch.float64)
    rho = charbonnier(x, A, EPS)
    assert rho[0].item() == pytest.approx(EPS ** (2 * A), rel=1e-12)
    np.testing.assert_allclose(rho.numpy(), (x.numpy() ** 2 + EPS**2) ** A, rtol=1e-12)
    assert rho[2] == rho[3]  # even
    assert rho[4].item() == pytest.approx(10.0 ** (2 * A), rel=1e-6)  # ~|x|^(2a) far from 0


def _np_ssim(x, y):
    """Reference SSIM map with explicit 3x3 windows over reflect-padded images (one channel)."""
    c1, c2 = 0.01**2, 0.03**2
    xp, yp = np.pad(x, 1, mode="reflect"), np.pad(y, 1, mode="reflect")
    out = np.empty_like(x)
    for i in range(x.shape[0]):
        for j in range(x.shape[1]):
            a, b = xp[i:i + 3, j:j + 3].ravel(), yp[i:i + 3, j:j + 3].ravel()
            mx, my = a.mean(), b.mean()
            vx, vy, cxy = a.var(), b.var(), ((a - mx) * (b - my)).mean()
            out[i, j] = ((2 * mx * my + c1) * (2 * cxy + c2)) / ((mx**2 + my**2 + c1) * (vx + vy + c2))
    return out


def test_ssim_matches_reference_and_identity():
    rng = np.random.default_rng(0)
    x = rng.random((2, 2, 6, 7))
    y = np.clip(x + 0.2 * rng.normal(size=x.shape), 0, 1)
    got = ssim(torch.from_numpy(x), torch.from_numpy(y)).numpy()
    assert got.shape == x.shape
    for b in range(2):
        for c in range(2):
            np.testing.assert_allclose(got[b, c], _np_ssim(x[b, c], y[b, c]), rtol=1e-9, atol=1e-12)
    assert got.max() < 1.0
    same = ssim(torch.from_numpy(x).float(), torch.from_numpy(x).float())
    torch.testing.assert_close(same, torch.ones_like(same), atol=1e-5, rtol=0)


def test_appearance_floor_for_identical_images():
    img = torch.rand(2, 3, 16, 20)
    loss = appearance_loss(img, img.clone())
    assert loss.item() == pytest.approx(EPS ** (2 * A), rel=1e-3)
    assert appearance_loss(img, torch.rand(2, 3, 16, 20)).item() > 10 * loss.item()


def test_appearance_terms_separately():
    pred, target = torch.rand(1, 3, 8, 9, dtype=torch.float64), torch.rand(1, 3, 8, 9, dtype=torch.float64)
    l1_only = appearance_loss(pred, target, alpha=0.0)
    expected_l1 = ((pred - target) ** 2 + EPS**2) ** A
    assert l1_only.item() == pytest.approx(expected_l1.mean().item(), rel=1e-10)
    ssim_only = appearance_loss(pred, target, alpha=1.0)
    dssim = ((1 - ssim(pred, target)) / 2).clamp(0, 1)
    assert ssim_only.item() == pytest.approx(((dssim**2 + EPS**2) ** A).mean().item(), rel=1e-10)
    mixed = appearance_loss(pred, target, alpha=0.85)
    assert mixed.item() == pytest.approx(0.85 * ssim_only.item() + 0.15 * l1_only.item(), rel=1e-10)


def test_appearance_mask_excludes_pixels():
    target = torch.rand(2, 3, 16, 20)
    pred = target.clone()
    pred[..., 10:] = torch.rand(2, 3, 16, 10)  # wrong on the right half
    mask = torch.zeros(2, 1, 16, 20)
    mask[..., :8] = 1.0  # away from the wrong half (SSIM has a 1-pixel reach)
    masked = appearance_loss(pred, target, mask=mask)
    assert masked.item() == pytest.approx(EPS ** (2 * A), rel=1e-3)
    assert appearance_loss(pred, target).item() > 10 * masked.item()
    # the masked mean equals the mean of the per-pixel map over the mask
    amap = appearance_map(pred, target)
    assert appearance_loss(pred, target, mask=1 - mask).item() == pytest.approx(
        amap[..., 8:].mean().item(), rel=1e-5)
    assert appearance_loss(pred, target, mask=torch.zeros_like(mask)).item() == 0.0


def test_shape_errors():
    with pytest.raises(BadInputError, match="ssim"):
        ssim(torch.rand(1, 3, 8, 8), torch.rand(1, 3, 8, 9))
    with pytest.raises(BadInputError, match="mask"):
        appearance_loss(torch.rand(1, 3, 8, 8), torch.rand(1, 3, 8, 8), mask=torch.ones(1, 1, 8, 7))


def test_batched_appearance_losses_equal_one_call_per_pair() -> None:
    from undemon.losses.appearance import appearance_losses

    g = torch.Generator().manual_seed(4)
    pairs = []
    for k in range(3):
        pred, target = torch.rand(2, 3, 12, 16, generator=g), torch.rand(2, 3, 12, 16, generator=g)
        mask = None if k == 0 else (torch.rand(2, 1, 12, 16, generator=g) > 0.3).float()
        pairs.append((pred, target, mask))
    batched = appearance_losses(pairs)
    for (pred, target, mask), got in zip(pairs, batched):
        torch.testing.assert_close(got, appearance_loss(pred, target, mask=mask), rtol=1e-6, atol=1e-7)
