"""``--mirror-consistency``: the PoseNet learns to give a snippet's mirror the mirrored motion."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from click.testing import CliRunner

from undemon.cli.train import main as train_main
from undemon.errors import BadInputError
from undemon.train.checkpoint import load_checkpoint
from undemon.train.config import TrainConfig
from undemon.train.init_weights import load_init
from undemon.train.trainer import Trainer


def _log(run: Path) -> list[dict]:
    return [json.loads(line) for line in (run / "log.jsonl").read_text().splitlines() if '"mirror"' in line]


@pytest.mark.slow
def test_the_term_alone_teaches_the_pose_net_to_commute_with_the_mirror(tiny_checkpoint: Path,
                                                                          tiny_kitti_raw: Path,
                                                                          tmp_path: Path) -> None:
    init = load_init(tiny_checkpoint)
    cfg = TrainConfig(**init.net_config, batch_size=2, lr=1e-3, steps=30, val_every=1000, checkpoint_every=15,
                      log_every=1, device="cpu", threads=1, freeze_disp=True, temporal_weight=0.0,
                      mirror_consistency=1.0, augment=False).validate()
    Trainer(cfg, tiny_kitti_raw, tmp_path / "run", log=lambda _: None, init=init).run(stop_at=15)
    resumed = Trainer(TrainConfig(device="cpu", threads=1, log_every=1), tiny_kitti_raw, tmp_path / "run", resume=True,
                      log=lambda _: None)
    assert resumed.cfg.mirror_consistency == 1.0
    resumed.run()
    terms = [r["mirror"] for r in _log(tmp_path / "run")]
    assert len(terms) == 30
    assert sum(terms[-5:]) < 0.5 * sum(terms[:5]), terms
    assert load_checkpoint(tmp_path / "run" / "last.pt")["config"]["mirror_consistency"] == 1.0


def test_without_the_option_no_term_is_computed(tiny_checkpoint: Path, tiny_kitti_raw: Path, tmp_path: Path) -> None:
    init = load_init(tiny_checkpoint)
    cfg = TrainConfig(**init.net_config, batch_size=2, steps=1, val_every=1000, log_every=1, device="cpu",
                      threads=1).validate()
    Trainer(cfg, tiny_kitti_raw, tmp_path / "run", log=lambda _: None, init=init).run()
    assert _log(tmp_path / "run") == []


def test_bad_weights_are_refused() -> None:
    with pytest.raises(BadInputError, match="must be >= 0"):
        TrainConfig(mirror_consistency=-1.0).validate()
    with pytest.raises(BadInputError, match="cannot be combined with --stereo-only"):
        TrainConfig(mirror_consistency=0.5, use_temporal=False).validate()


def test_mirror_consistency_cli(tiny_kitti_raw: Path, tmp_path: Path) -> None:
    runner = CliRunner()
    base = ["--data", str(tiny_kitti_raw), "--steps", "1", "--batch-size", "2", "--threads", "1", "--device", "cpu",
            "--height", "128", "--width", "256", "--width-mult", "0.0625"]
    result = runner.invoke(train_main, [*base, "--out", str(tmp_path / "a"), "--mirror-consistency", "0.5"])
    assert result.exit_code == 0, result.output
    assert "mirror" in result.output
    assert load_checkpoint(tmp_path / "a" / "last.pt")["config"]["mirror_consistency"] == 0.5
    result = runner.invoke(train_main, [*base, "--out", str(tmp_path / "b"), "--mirror-consistency", "-1"])
    assert result.exit_code == 2 and "must be >= 0" in result.output and "Traceback" not in result.output
    assert not (tmp_path / "b").exists()
