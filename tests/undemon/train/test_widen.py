"""Widening a trained DispNet keeps its disparities exactly, and the new channels can learn."""

from __future__ import annotations

from pathlib import Path

import pytest
import torch
from click.testing import CliRunner

from undemon.cli.train import main as train_main
from undemon.errors import BadInputError
from undemon.nets import DispNet
from undemon.train.checkpoint import load_checkpoint
from undemon.train.init_weights import load_init, widened
from undemon.train.widen import widen_disp_state

ROOT = Path(__file__).resolve().parents[3]


def _trained_like(width_mult: float, min_channels: int, seed: int) -> DispNet:
    """A DispNet with random non-zero biases too (a trained net's are not zero)."""
    torch.manual_seed(seed)
    net = DispNet(width_mult=width_mult, min_channels=min_channels)
    with torch.no_grad():
        for m in net.modules():
            if isinstance(m, torch.nn.Conv2d):
                m.bias.normal_(0.0, 0.05)
    return net.eval()


@pytest.mark.parametrize(("narrow", "wide", "floor"), [(0.0625, 0.125, 4), (0.0625, 0.25, 4), (0.25, 0.5, 16)])
def test_the_wider_network_computes_the_same_disparities(narrow: float, wide: float, floor: int) -> None:
    trained = _trained_like(narrow, floor, seed=0)
    torch.manual_seed(1)
    wider = DispNet(width_mult=wide, min_channels=floor).eval()
    state = widen_disp_state(trained.state_dict(), DispNet(width_mult=narrow, min_channels=floor), wider)
    wider.load_state_dict(state)
    assert sum(p.numel() for p in wider.parameters()) > 1.5 * sum(p.numel() for p in trained.parameters())
    x = torch.rand(2, 3, 128, 256)
    with torch.no_grad():
        before, after = trained(x), wider(x)
    for a, b in zip(before, after):
        torch.testing.assert_close(b, a, rtol=1e-5, atol=1e-7)
    # the new channels are live: they have filters of their own and a gradient reaches what they feed
    new_filters = state["iconvs.0.0.weight"][trained.iconvs[0][0].out_channels:]
    assert new_filters.abs().sum() > 0
    wider.train()
    sum(d.mean() for d in wider(x)).backward()
    grad = wider.iconvs[1][0].weight.grad  # iconv 1 reads up-conv 1's output, whose new channels are silent
    c_in_old = trained.upconvs[1].conv[0].out_channels
    c_in_new = wider.upconvs[1].conv[0].out_channels
    assert grad[:, c_in_old:c_in_new].abs().sum() > 0


def test_narrowing_is_refused() -> None:
    with pytest.raises(BadInputError, match="narrower"):
        widen_disp_state(DispNet(width_mult=0.125, min_channels=4).state_dict(), DispNet(width_mult=0.125,
                                                                                         min_channels=4),
                         DispNet(width_mult=0.0625, min_channels=4))
    with pytest.raises(BadInputError, match="without a decoder normalisation"):
        widen_disp_state({}, DispNet(width_mult=0.0625, min_channels=4, decoder_norm="group"),
                         DispNet(width_mult=0.125, min_channels=4, decoder_norm="group"))


def test_init_widens_an_exported_folder(tiny_model_dir: Path) -> None:
    init = load_init(tiny_model_dir)
    wide = widened(init, 0.125)
    assert wide.net_config["width_mult"] == 0.125 and wide.step == init.step
    assert "widened from 0.0625 to 0.125" in wide.source
    assert wide.pose_state is init.pose_state  # the PoseNet is not touched
    assert widened(init, init.net_config["width_mult"]) is init


def test_the_command_widens_with_a_larger_width_mult(tiny_checkpoint: Path, tiny_kitti_raw: Path,
                                                    tmp_path: Path) -> None:
    base = ["--data", str(tiny_kitti_raw), "--steps", "1", "--batch-size", "2", "--threads", "1", "--device", "cpu",
            "--init", str(tiny_checkpoint)]
    result = CliRunner().invoke(train_main, [*base, "--out", str(tmp_path / "a"), "--width-mult", "0.125"])
    assert result.exit_code == 0, result.output
    assert "widened from 0.0625 to 0.125" in result.output
    state = load_checkpoint(tmp_path / "a" / "last.pt")
    assert state["config"]["width_mult"] == 0.125
    assert state["disp_net"]["iconvs.0.0.weight"].shape[0] == 64  # 512 x 0.125
    # a narrower one than the weights: one line, exit 2
    result = CliRunner().invoke(train_main, [*base, "--out", str(tmp_path / "b"), "--width-mult", "0.03125"])
    assert result.exit_code == 2 and "width-mult 0.0625, not 0.03125" in result.output
