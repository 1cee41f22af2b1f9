"""``--freeze-disp``: the PoseNet trains alone; the DispNet keeps the weights it started from."""

from __future__ import annotations

from pathlib import Path

import pytest
import torch
from click.testing import CliRunner

from undemon.cli.train import main as train_main
from undemon.errors import BadInputError
from undemon.train.checkpoint import load_checkpoint
from undemon.train.config import TrainConfig
from undemon.train.init_weights import load_init
from undemon.train.trainer import Trainer


def _config(init_config: dict, **kw) -> TrainConfig:
    return TrainConfig(**init_config, batch_size=2, lr=1e-3, val_every=1000, checkpoint_every=2, log_every=1,
                       device="cpu", threads=1, **kw).validate()


def test_only_the_pose_net_moves_and_resume_keeps_it(tiny_checkpoint: Path, tiny_kitti_raw: Path,
                                                    tmp_path: Path) -> None:
    init = load_init(tiny_checkpoint)
    trainer = Trainer(_config(init.net_config, steps=4, freeze_disp=True), tiny_kitti_raw, tmp_path / "run",
                      log=lambda _: None, init=init)
    assert all(not p.requires_grad for p in trainer.disp_net.parameters())
    optimised = {id(p) for group in trainer.optimizer.param_groups for p in group["params"]}
    assert optimised == {id(p) for p in trainer.pose_net.parameters()}
    trainer.run(stop_at=2)
    state = load_checkpoint(tmp_path / "run" / "last.pt")
    for key, value in init.disp_state.items():
        assert torch.equal(state["disp_net"][key], value), key
    assert any(not torch.equal(state["pose_net"][k], v) for k, v in init.pose_state.items())
    assert state["config"]["freeze_disp"] is True
    resumed = Trainer(_config(init.net_config, steps=4), tiny_kitti_raw, tmp_path / "run", resume=True,
                      log=lambda _: None)
    assert resumed.cfg.freeze_disp
    resumed.run()
    state = load_checkpoint(tmp_path / "run" / "last.pt")
    assert state["step"] == 4
    for key, value in init.disp_state.items():
        assert torch.equal(state["disp_net"][key], value), key


def test_a_frozen_disp_net_needs_weights_and_the_temporal_loss(tiny_kitti_raw: Path, tmp_path: Path) -> None:
    with pytest.raises(BadInputError, match="give them with --init"):
        Trainer(TrainConfig(height=128, width=256, width_mult=1 / 16, min_channels=4, batch_size=2, steps=1,
                            device="cpu", threads=1, freeze_disp=True).validate(),
                tiny_kitti_raw, tmp_path / "run", log=lambda _: None)
    for other in ({"use_temporal": False}, {"stereo_warmup": 0.5}):
        with pytest.raises(BadInputError, match="trains the PoseNet alone"):
            TrainConfig(freeze_disp=True, **other).validate()


def test_freeze_disp_cli(tiny_checkpoint: Path, tiny_kitti_raw: Path, tmp_path: Path) -> None:
    runner = CliRunner()
    base = ["--data", str(tiny_kitti_raw), "--steps", "1", "--batch-size", "2", "--threads", "1", "--device", "cpu"]
    result = runner.invoke(train_main, [*base, "--out", str(tmp_path / "a"), "--freeze-disp",
                                        "--init", str(tiny_checkpoint)])
    assert result.exit_code == 0, result.output
    assert load_checkpoint(tmp_path / "a" / "last.pt")["config"]["freeze_disp"] is True
    result = runner.invoke(train_main, [*base, "--out", str(tmp_path / "b"), "--freeze-disp"])
    assert result.exit_code == 2 and "give them with --init" in result.output
    assert not (tmp_path / "b").exists()
    assert "Traceback" not in result.output
    result = runner.invoke(train_main, [*base, "--out", str(tmp_path / "c"), "--freeze-disp", "--stereo-only",
                                        "--init", str(tiny_checkpoint)])
    assert result.exit_code == 2 and "cannot be combined with --stereo-only" in result.output
    result = runner.invoke(train_main, [*base, "--out", str(tmp_path / "d"), "--init", str(tiny_checkpoint)])
    assert load_checkpoint(tmp_path / "d" / "last.pt")["config"]["freeze_disp"] is False
