import pytest
import torch

from undemon.errors import BadInputError
from undemon.losses import lr_consistency_loss, spatial_loss, temporal_loss

FLOOR = 1e-3 ** (2 * 0.45)


def test_spatial_loss_is_lowest_at_the_true_disparity(scene):
    batch, truth = scene
    c = 1
    left, right = batch["left"][:, c], batch["right"][:, c]
    b, _, h, w = left.shape

    def at(d):
        disp = torch.full((b, 1, h, w), d)
        return spatial_loss(left, right, disp, disp)

    best, parts = at(truth["disp"])
    assert set(parts) == {"left", "right"}
    assert best.item() == pytest.approx((parts["left"] + parts["right"]).item())
    for factor in (0.8, 0.95, 1.05, 1.25):
        assert at(truth["disp"] * factor)[0].item() > best.item()
    # the error left at the truth is the occluded border strip only (border clamp)
    assert best.item() < 2 * FLOOR + 0.03


def test_lr_consistency_floor_and_penalty():
    d = torch.full((2, 1, 16, 32), 0.1)
    assert lr_consistency_loss(d, d).item() == pytest.approx(2 * FLOOR, rel=1e-4)
    d_r = d.clone()
    d_r[..., 10:20] = 0.2
    assert lr_consistency_loss(d, d_r).item() > 5 * FLOOR
    d_l = d.clone().requires_grad_()
    lr_consistency_loss(d_l, d_r).backward()
    assert d_l.grad.abs().sum() > 0


def test_temporal_loss_true_pose_beats_wrong_ones(scene):
    batch, truth = scene
    left = batch["left"]
    b, n, _, h, w = left.shape
    target, sources = left[:, 1], [left[:, 0], left[:, 2]]
    depth = torch.full((b, 1, h, w), truth["depth"])
    K, T = batch["K"], truth["T"]
    best = temporal_loss(target, sources, depth, T, K)
    # near the floor for both sources: pixels that leave a source's view are masked out (without
    # the mask the border-clamped strip alone would put this at ~5 FLOOR)
    assert best.item() < 2 * 1.4 * FLOOR
    inverted = torch.linalg.inv(T)
    assert temporal_loss(target, sources, depth, inverted, K).item() > 3 * best.item()
    assert temporal_loss(target, sources, depth * 1.5, T, K).item() > 2 * best.item()
    mean = temporal_loss(target, sources, depth, T, K, reduction="mean")
    assert mean.item() == pytest.approx(best.item() / 2, rel=1e-6)


def test_temporal_loss_checks_pose_count(scene):
    batch, truth = scene
    left = batch["left"]
    depth = torch.full((2, 1, 64, 128), truth["depth"])
    with pytest.raises(BadInputError, match="temporal_loss"):
        temporal_loss(left[:, 1], [left[:, 0]], depth, truth["T"], batch["K"])
