import dataclasses

import pytest
import torch

from undemon.errors import BadInputError
from undemon.geometry import mat_to_pose_vec
from undemon.losses import PART_KEYS, LossWeights, UndemonLoss, smoothness_loss, spatial_loss
from undemon.losses.undemon_loss import _rig_conjugate


def _pyramid(b, h, w, value=None, scales=4, seed=0, grad=True):
    """Disparity leaves [B, 2, H/2^s, W/2^s]: constant ``value`` or smooth random in [0.02, 0.08]."""
    g = torch.Generator().manual_seed(seed)
    levels = []
    for s in range(scales):
        hs, ws = h // 2**s, w // 2**s
        if value is None:
            coarse = torch.rand(b, 2, 4, 8, generator=g)
            d = 0.02 + 0.06 * torch.nn.functional.interpolate(coarse, size=(hs, ws), mode="bilinear")
        else:
            d = torch.full((b, 2, hs, ws), float(value))
        levels.append(d.requires_grad_(grad))
    return levels


def _random_batch(b=2, n=3, h=64, w=128, seed=0):
    g = torch.Generator().manual_seed(seed)
    K = torch.tensor([[0.58 * w, 0, w / 2], [0, 1.9 * h, h / 2], [0, 0, 1.0]]).expand(b, 3, 3)
    return {"left": torch.rand(b, n, 3, h, w, generator=g), "right": torch.rand(b, n, 3, h, w, generator=g),
            "K": K.clone(), "baseline": torch.full((b,), 0.54)}


def _poses(b, n, seed=0):
    g = torch.Generator().manual_seed(seed)
    vec = torch.randn(b, n - 1, 6, generator=g) * torch.tensor([0.2, 0.05, 0.5, 0.01, 0.01, 0.01])
    return vec.requires_grad_()


def test_random_batch_total_parts_and_gradients():
    batch = _random_batch()
    disps = _pyramid(2, 64, 128)
    poses = _poses(2, 3)
    total, parts = UndemonLoss()(disps, batch, poses)
    assert total.dim() == 0 and torch.isfinite(total)
    assert set(parts) == set(PART_KEYS)
    for key in PART_KEYS:
        assert parts[key].dim() == 0 and not parts[key].requires_grad and parts[key] > 0
    sum_parts = parts["spatial"] + parts["temporal"] + parts["smooth"] + parts["left_right"]
    assert total.item() == pytest.approx(sum_parts.item(), rel=1e-6)
    assert parts["total"].item() == pytest.approx(total.item())
    total.backward()
    for d in disps:
        assert torch.isfinite(d.grad).all() and d.grad[:, 0].abs().sum() > 0 and d.grad[:, 1].abs().sum() > 0
    assert torch.isfinite(poses.grad).all() and bool(torch.all(poses.grad != 0))


def test_spatial_alone_reaches_both_disparities_at_every_scale():
    w = LossWeights(temporal=0.0, smoothness=0.0, use_lr_consistency=False)
    disps = _pyramid(2, 64, 128, seed=1)
    total, parts = UndemonLoss(w)(disps, _random_batch(seed=1), None)
    assert parts["temporal"].item() == 0.0 and parts["left_right"].item() == 0.0 and parts["smooth"].item() == 0.0
    total.backward()
    for d in disps:
        assert d.grad[:, 0].abs().sum() > 0 and d.grad[:, 1].abs().sum() > 0


def test_temporal_alone_reaches_left_disparity_and_poses():
    w = LossWeights(spatial=0.0, smoothness=0.0, use_lr_consistency=False)
    disps = _pyramid(2, 64, 128, seed=2)
    poses = _poses(2, 3, seed=2)
    total, parts = UndemonLoss(w)(disps, _random_batch(seed=2), poses)
    assert parts["temporal"].item() > 0
    total.backward()
    assert bool(torch.all(poses.grad != 0))
    for d in disps:
        assert d.grad[:, 0].abs().sum() > 0       # depth comes from the left disparity
        assert d.grad[:, 1].abs().sum() == 0      # the right stream is off by default
    # with the right stream on, the right disparity gets temporal gradients too
    disps = _pyramid(2, 64, 128, seed=2)
    total, _ = UndemonLoss(dataclasses.replace(w, temporal_right=True))(disps, _random_batch(seed=2),
                                                                        _poses(2, 3, seed=2))
    total.backward()
    assert all(d.grad[:, 1].abs().sum() > 0 for d in disps)


def test_rendered_truth_scores_best(scene):
    batch, truth = scene
    poses_true = mat_to_pose_vec(truth["T"])
    loss = UndemonLoss(LossWeights(temporal_right=True))
    best, parts = loss(_pyramid(2, 64, 128, value=truth["disp"], grad=False), batch, poses_true)
    # a wrong metric scale (disparity) or the inverse motion costs more, in total and per term
    for f in (0.85, 1.2):
        worse, wparts = loss(_pyramid(2, 64, 128, value=truth["disp"] * f, grad=False), batch, poses_true)
        assert worse.item() > best.item()
        assert wparts["spatial"].item() > parts["spatial"].item()
        assert wparts["temporal"].item() > parts["temporal"].item()
    inv = mat_to_pose_vec(torch.linalg.inv(truth["T"]))
    worse, wparts = loss(_pyramid(2, 64, 128, value=truth["disp"], grad=False), batch, inv)
    assert wparts["temporal"].item() > 3 * parts["temporal"].item()
    # constant disparity: smoothness at its floor, LR consistency at its floor (2 rho(0) per scale)
    assert parts["smooth"].item() == 0.0
    assert parts["left_right"].item() == pytest.approx(4 * 2 * 1e-3 ** 0.9, rel=1e-3)


def test_rig_conjugation_matches_rendered_right_cameras(scene):
    _, truth = scene
    C_r = truth["C_right"]
    T_right_true = torch.stack([torch.stack([torch.linalg.inv(C_r[i, j]) @ C_r[i, 1] for j in (0, 2)])
                                for i in range(C_r.shape[0])])
    got = _rig_conjugate(truth["T"].double(), torch.full((C_r.shape[0],), 0.54, dtype=torch.float64))
    torch.testing.assert_close(got, T_right_true, atol=1e-6, rtol=0)
    assert (truth["T"].double() - T_right_true).abs().max() > 1e-3  # conjugation matters with rotation


def test_single_scale_parts_match_direct_calls(scene_factory):
    batch, truth = scene_factory(b=1, n=2, h=32, w=64)
    w = LossWeights(num_scales=1)
    disps = _pyramid(1, 32, 64, seed=3, scales=2, grad=False)
    _, parts = UndemonLoss(w)(disps, batch, mat_to_pose_vec(truth["T"]))
    left, right = batch["left"][:, 0], batch["right"][:, 0]   # n = 2: the target is frame 0
    d_l, d_r = disps[0][:, :1], disps[0][:, 1:]
    assert parts["spatial"].item() == pytest.approx(spatial_loss(left, right, d_l, d_r)[0].item(), rel=1e-6)
    smooth = 0.1 * (smoothness_loss(d_l, left) + smoothness_loss(d_r, right))
    assert parts["smooth"].item() == pytest.approx(smooth.item(), rel=1e-6)


def _shrink(x, f):
    return torch.nn.functional.interpolate(x.flatten(0, 1), scale_factor=f, mode="area").unflatten(0, x.shape[:2])


def _quarter_size_k(K: torch.Tensor) -> torch.Tensor:
    """K of the image area-resized to 1/4: focal lengths x 0.25, principal point as a pixel centre."""
    out = K * torch.tensor([[0.25], [0.25], [1.0]])
    out[..., 0, 2] = (K[..., 0, 2] + 0.5) * 0.25 - 0.5
    out[..., 1, 2] = (K[..., 1, 2] + 0.5) * 0.25 - 0.5
    return out


def test_coarse_scales_use_area_resized_images_and_scaled_k():
    """Scale 2's terms equal the scale-0 terms of a batch pre-shrunk 4x with area interpolation."""
    batch = _random_batch(b=1, n=3, h=32, w=64, seed=4)
    disps = _pyramid(1, 32, 64, seed=4, scales=3, grad=False)
    poses = _poses(1, 3, seed=4).detach()
    small = {"left": _shrink(batch["left"], 0.25), "right": _shrink(batch["right"], 0.25),
             "K": _quarter_size_k(batch["K"]), "baseline": batch["baseline"]}
    # scale-0 weights that make the direct call weigh smoothness as scale 2 does (0.1 / 4)
    _, direct = UndemonLoss(LossWeights(num_scales=1, smoothness=0.1 / 4))([disps[2]], small, poses)
    _, three = UndemonLoss(LossWeights(num_scales=3))(disps, batch, poses)
    _, two = UndemonLoss(LossWeights(num_scales=2))(disps, batch, poses)
    for key in ("spatial", "temporal", "smooth", "left_right"):
        assert (three[key] - two[key]).item() == pytest.approx(direct[key].item(), rel=1e-4)


def test_smoothness_weight_halves_per_scale():
    batch = _random_batch(b=1, n=3, h=64, w=128, seed=5)
    disps = _pyramid(1, 64, 128, seed=5, grad=False)
    _, parts = UndemonLoss(LossWeights(smoothness=0.3))(disps, batch, None)
    expected = 0.0
    for s, d in enumerate(disps):
        left, right = _shrink(batch["left"][:, 1:2], 0.5**s)[:, 0], _shrink(batch["right"][:, 1:2], 0.5**s)[:, 0]
        expected += 0.3 / 2**s * (smoothness_loss(d[:, :1], left) + smoothness_loss(d[:, 1:], right)).item()
    assert parts["smooth"].item() == pytest.approx(expected, rel=1e-5)


def test_bad_inputs():
    batch = _random_batch(b=2, n=3, h=32, w=64)
    disps = _pyramid(2, 32, 64, grad=False)
    loss = UndemonLoss()
    with pytest.raises(BadInputError, match="poses"):
        loss(disps, batch, torch.zeros(2, 3, 6))
    with pytest.raises(BadInputError, match="disparity scales"):
        loss(disps[:3], batch, None)
    with pytest.raises(BadInputError, match="'K'"):
        loss(disps, {k: v for k, v in batch.items() if k != "K"}, None)
    with pytest.raises(BadInputError, match="smoothness"):
        LossWeights(smoothness=-1.0)
    with pytest.raises(BadInputError, match="temporal_reduction"):
        LossWeights(temporal_reduction="max")


def test_full_resolution_loss_reconstructs_coarse_scales_at_the_input_size():
    """Scale 2 under ``full_resolution``: reconstruction and left-right terms of the upsampled
    disparity against the full-size batch; smoothness of the coarse disparity at its own size."""
    import torch.nn.functional as F

    batch = _random_batch(b=1, n=3, h=32, w=64, seed=5)
    disps = _pyramid(1, 32, 64, seed=5, scales=3, grad=False)
    poses = _poses(1, 3, seed=5).detach()
    up = F.interpolate(disps[2], size=(32, 64), mode="bilinear", align_corners=False)
    _, three = UndemonLoss(LossWeights(num_scales=3, full_resolution=True))(disps, batch, poses)
    _, two = UndemonLoss(LossWeights(num_scales=2, full_resolution=True))(disps, batch, poses)
    _, at_full = UndemonLoss(LossWeights(num_scales=1))([up], batch, poses)
    for key in ("spatial", "temporal", "left_right"):
        assert (three[key] - two[key]).item() == pytest.approx(at_full[key].item(), rel=1e-4)
    small = {"left": _shrink(batch["left"], 0.25), "right": _shrink(batch["right"], 0.25),
             "K": _quarter_size_k(batch["K"]), "baseline": batch["baseline"]}
    _, coarse = UndemonLoss(LossWeights(num_scales=1, smoothness=0.1 / 4))([disps[2]], small, poses)
    assert (three["smooth"] - two["smooth"]).item() == pytest.approx(coarse["smooth"].item(), rel=1e-4)
    # and it is not the per-scale objective
    _, per_scale = UndemonLoss(LossWeights(num_scales=3))(disps, batch, poses)
    assert abs(per_scale["spatial"].item() - three["spatial"].item()) > 1e-4
    # scale 0 is the same either way
    _, one_full = UndemonLoss(LossWeights(num_scales=1, full_resolution=True))(disps, batch, poses)
    _, one = UndemonLoss(LossWeights(num_scales=1))(disps, batch, poses)
    assert one_full["spatial"].item() == pytest.approx(one["spatial"].item(), rel=1e-6)
