"""DispNet / PoseNet: shapes, output ranges, parameter counts at the paper's sizes."""

from __future__ import annotations

import pytest
import torch

from undemon.nets import DispNet, PoseNet


def n_params(module: torch.nn.Module) -> int:
    return sum(p.numel() for p in module.parameters())


def test_paper_size_parameter_counts() -> None:
    # Paper / docs/DESIGN.md section 5: DispNet 31.6M, PoseNet about 4.3M at 256x512, n = 3 (within 2%).
    assert n_params(DispNet()) == pytest.approx(31.6e6, rel=0.02)
    assert n_params(PoseNet(snippet=3, height=256, width=512)) == pytest.approx(4.3e6, rel=0.02)


def test_dispnet_scales_shapes_and_range() -> None:
    torch.manual_seed(0)
    net = DispNet(width_mult=1 / 16, min_channels=4)
    out = net(torch.rand(2, 3, 128, 256))
    assert [tuple(o.shape) for o in out] == [(2, 2, 128 >> s, 256 >> s) for s in range(4)]
    for o in out:
        assert torch.all(o > 0) and torch.all(o <= 0.3)


def test_dispnet_range_holds_for_extreme_inputs() -> None:
    net = DispNet(width_mult=1 / 16, min_channels=4)
    with torch.no_grad():
        for head in net.disp_heads.values():  # saturate the sigmoid both ways
            head.conv.weight.normal_(std=1e4)
        out = net(torch.rand(1, 3, 128, 128) * 10 - 5)
    assert torch.all(out[0] > 0) and torch.all(out[0] <= 0.3)
    assert float(out[0].min()) < 1e-4 and float(out[0].max()) > 0.2999  # both ends reached


def test_dispnet_finest_only_output() -> None:
    full = DispNet(width_mult=1 / 16, min_channels=4)
    finest = DispNet(width_mult=1 / 16, min_channels=4, num_outputs=1)
    finest.load_state_dict(full.state_dict())
    x = torch.rand(1, 3, 128, 128)
    with torch.no_grad():
        assert len(finest(x)) == 1
        torch.testing.assert_close(finest(x)[0], full(x)[0])


def test_dispnet_rejects_sizes_not_multiple_of_128() -> None:
    with pytest.raises(ValueError, match="multiples of 128"):
        DispNet(width_mult=1 / 16, min_channels=4)(torch.rand(1, 3, 100, 128))


@pytest.mark.parametrize("snippet", [2, 3, 5])
def test_posenet_output_shape(snippet: int) -> None:
    net = PoseNet(snippet=snippet, height=128, width=256, width_mult=0.125)
    out = net(torch.rand(2, 3 * snippet, 128, 256))
    assert out.shape == (2, snippet - 1, 6)
    assert torch.isfinite(out).all()


def test_posenet_rejects_wrong_input() -> None:
    net = PoseNet(snippet=3, height=128, width=256, width_mult=0.125)
    with pytest.raises(ValueError, match="PoseNet expects"):
        net(torch.rand(1, 6, 128, 256))
    with pytest.raises(ValueError, match="snippet must be"):
        PoseNet(snippet=4)


def test_initial_disparity_is_small_and_varies() -> None:
    # He init keeps the signal alive through ~30 ReLU layers; the heads start near 1% of the width.
    torch.manual_seed(0)
    with torch.no_grad():
        out = DispNet(width_mult=0.25)(torch.rand(2, 3, 128, 256))
    for o in out:
        assert 0.005 < float(o.median()) < 0.02
        assert float(o.std()) > 1e-5


def test_width_multiplier_keeps_channel_floor() -> None:
    net = DispNet(width_mult=0.25)  # default floor 16: the 16-channel full-resolution stage stays 16
    assert net.iconvs[-1][0].out_channels == 16
    assert n_params(net) < n_params(DispNet(width_mult=0.5)) < n_params(DispNet())


def test_decoder_group_norm_sits_in_the_decoder_only() -> None:
    torch.manual_seed(0)
    plain = DispNet(width_mult=0.25)
    normed = DispNet(width_mult=0.25, decoder_norm="group")
    norms = [name for name, m in normed.named_modules() if isinstance(m, torch.nn.GroupNorm)]
    assert len(norms) == 14  # after the up-conv and the i-conv of each of the 7 decoder stages
    assert all(name.startswith(("upconvs.", "iconvs.")) for name in norms)
    assert not any(isinstance(m, torch.nn.GroupNorm) for m in plain.modules())
    # without it the parameters keep the paper network's names (exported folders load into it)
    assert "iconvs.0.0.weight" in plain.state_dict() and "iconvs.0.1.weight" not in plain.state_dict()
    assert "iconvs.0.1.weight" in normed.state_dict()  # the GroupNorm's scale
    x = torch.rand(2, 3, 128, 256)
    out = normed(x)
    assert [tuple(d.shape) for d in out] == [(2, 2, 128 // 2**s, 256 // 2**s) for s in range(4)]
    # GroupNorm has no batch statistics: an image's output does not depend on the rest of its batch
    normed.eval()
    with torch.no_grad():
        torch.testing.assert_close(normed(x[:1])[0], normed(x)[0][:1], rtol=1e-4, atol=1e-6)
    with pytest.raises(ValueError, match="decoder_norm must be one of none, group"):
        DispNet(decoder_norm="batch")
