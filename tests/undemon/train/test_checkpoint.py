"""Checkpoints: round trip, atomic write, refusal of unsafe or foreign files."""

from __future__ import annotations

import os
import pickle
from pathlib import Path

import pytest
import torch

from undemon.atomic import is_temp_file
from undemon.errors import ModelError
from undemon.train.checkpoint import build_networks, load_checkpoint, save_checkpoint

CONFIG = {"height": 128, "width": 256, "width_mult": 0.0625, "snippet": 3, "min_channels": 4}


def make_state() -> dict:
    disp, pose = build_networks(CONFIG)
    return {"step": 7, "config": CONFIG, "disp_net": disp.state_dict(), "pose_net": pose.state_dict(),
            "camera": {"fx": 150.0, "fy": 150.0, "cx": 128.0, "cy": 64.0, "width": 256, "height": 128},
            "baseline_m": 0.54}


def test_round_trip(tmp_path: Path) -> None:
    state = make_state()
    path = save_checkpoint(tmp_path / "a.pt", state)
    loaded = load_checkpoint(path)
    assert loaded["step"] == 7 and loaded["baseline_m"] == 0.54
    disp, _ = build_networks(loaded["config"])
    disp.load_state_dict(loaded["disp_net"])
    for k, v in state["disp_net"].items():
        torch.testing.assert_close(disp.state_dict()[k], v)
    assert not [p for p in tmp_path.iterdir() if is_temp_file(p)]


class Payload:
    def __reduce__(self):  # a pickle that runs code when loaded
        return (os.system, ("touch PWNED",))


def test_malicious_pickle_is_refused_not_executed(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(tmp_path)
    bad = tmp_path / "evil.pt"
    torch.save({"format": "undemon-checkpoint", "x": Payload()}, bad)
    with pytest.raises(ModelError, match="refused"):
        load_checkpoint(bad)
    assert not (tmp_path / "PWNED").exists()
    raw = tmp_path / "raw.pt"
    raw.write_bytes(pickle.dumps(Payload()))
    with pytest.raises(ModelError):
        load_checkpoint(raw)
    assert not (tmp_path / "PWNED").exists()


def test_truncated_empty_foreign_and_newer(tmp_path: Path) -> None:
    good = save_checkpoint(tmp_path / "good.pt", make_state())
    truncated = tmp_path / "trunc.pt"
    truncated.write_bytes(good.read_bytes()[: good.stat().st_size // 2])
    with pytest.raises(ModelError, match="trunc.pt"):
        load_checkpoint(truncated)
    empty = tmp_path / "empty.pt"
    empty.write_bytes(b"")
    with pytest.raises(ModelError, match="empty"):
        load_checkpoint(empty)
    foreign = tmp_path / "foreign.pt"
    torch.save({"weights": torch.zeros(2)}, foreign)
    with pytest.raises(ModelError, match="not an undemon checkpoint"):
        load_checkpoint(foreign)
    newer = tmp_path / "newer.pt"
    torch.save({**torch.load(good, weights_only=True), "format_version": 99}, newer)
    with pytest.raises(ModelError, match="newer"):
        load_checkpoint(newer)
    with pytest.raises(ModelError, match="not found"):
        load_checkpoint(tmp_path / "missing.pt")


def test_networks_from_a_training_config_with_default_pose_width() -> None:
    from undemon.train.config import TrainConfig

    config = TrainConfig(height=128, width=256, width_mult=0.0625, min_channels=4).to_dict()
    assert config["pose_width_mult"] is None
    disp, pose = build_networks(config)
    assert pose(torch.rand(1, 9, 128, 256)).shape == (1, 2, 6)
