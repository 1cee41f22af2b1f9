"""Checkpoint averaging: the element-wise mean of real training checkpoints, usable by export and --init."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest
import torch

from undemon.errors import BadInputError
from undemon.train.average import average_checkpoints
from undemon.train.checkpoint import file_sha256, load_checkpoint
from undemon.train.config import TrainConfig
from undemon.train.init_weights import load_init
from undemon.train.trainer import Trainer


def tiny_config(**kw) -> TrainConfig:
    return TrainConfig(**{**dict(height=128, width=256, width_mult=1 / 16, min_channels=4, batch_size=2, lr=1e-3,
                                 val_every=1000, checkpoint_every=2, log_every=1, device="cpu", threads=1),
                                 **kw}).validate()


@pytest.fixture(scope="module")
def two_checkpoints(tiny_kitti_raw: Path, tmp_path_factory: pytest.TempPathFactory) -> list[Path]:
    run = tmp_path_factory.mktemp("avg") / "run"
    trainer = Trainer(tiny_config(steps=4, checkpoint_every=2, keep_checkpoints=3), tiny_kitti_raw, run,
                      log=lambda _: None)
    trainer.run()
    return [run / "step_0000002.pt", run / "step_0000004.pt"]


def test_the_average_is_the_element_wise_mean_and_keeps_the_last_steps_rig(two_checkpoints: list[Path],
                                                                          tmp_path: Path) -> None:
    a, b = (load_checkpoint(p) for p in two_checkpoints)
    out = tmp_path / "mean.pt"
    average_checkpoints(list(reversed(two_checkpoints)), out)
    mean = load_checkpoint(out)
    for net in ("disp_net", "pose_net"):
        changed = 0
        for key, value in mean[net].items():
            torch.testing.assert_close(value, (a[net][key].double() + b[net][key].double()).div(2).float(),
                                       rtol=0, atol=1e-7)
            changed += not torch.equal(a[net][key], b[net][key])
        assert changed > 0  # the two checkpoints really differ
    assert mean["step"] == 4 and mean["camera"] == b["camera"] and mean["baseline_m"] == b["baseline_m"]
    assert [s["step"] for s in mean["averaged_from"]] == [2, 4]
    assert mean["averaged_from"][1]["sha256"] == file_sha256(two_checkpoints[1])
    assert "optimizer" not in mean


def test_init_and_export_read_the_average(two_checkpoints: list[Path], tmp_path: Path) -> None:
    out = tmp_path / "mean.pt"
    average_checkpoints(two_checkpoints, out)
    init = load_init(out)
    assert init.step == 4 and init.net_config["width_mult"] == load_checkpoint(out)["config"]["width_mult"]
    from undemon.export import export_checkpoint

    export_checkpoint(out, tmp_path / "model", log=lambda _: None)
    assert (tmp_path / "model" / "disp.onnx").is_file() and (tmp_path / "model" / "pose.onnx").is_file()


def test_resume_from_an_average_is_refused_in_one_line(two_checkpoints: list[Path], tiny_kitti_raw: Path,
                                                       tmp_path: Path) -> None:
    run = tmp_path / "run"
    run.mkdir()
    average_checkpoints(two_checkpoints, run / "last.pt")
    with pytest.raises(BadInputError, match="averaged weights, with no optimiser state to resume"):
        Trainer(tiny_config(steps=6), tiny_kitti_raw, run, resume=True, log=lambda _: None)


def test_bad_inputs_get_one_line_errors(two_checkpoints: list[Path], tmp_path: Path) -> None:
    with pytest.raises(BadInputError, match="two or more"):
        average_checkpoints(two_checkpoints[:1], tmp_path / "x.pt")
    with pytest.raises(BadInputError, match="would replace"):
        average_checkpoints(two_checkpoints, two_checkpoints[0])
    other = load_checkpoint(two_checkpoints[0])
    other["config"]["width_mult"] = other["config"]["width_mult"] * 2
    from undemon.train.checkpoint import save_checkpoint

    odd = save_checkpoint(tmp_path / "odd.pt", {k: v for k, v in other.items() if k not in ("format",
                                                                                            "format_version")})
    with pytest.raises(BadInputError, match="differ .* in width_mult"):
        average_checkpoints([two_checkpoints[0], odd], tmp_path / "y.pt")
    (tmp_path / "junk.pt").write_bytes(b"not a checkpoint")
    done = subprocess.run([sys.executable, "-m", "undemon.train.average", str(tmp_path / "z.pt"),
                           str(two_checkpoints[0]), str(tmp_path / "junk.pt")], capture_output=True, text=True)
    assert done.returncode == 2 and done.stderr.startswith("error: ") and "Traceback" not in done.stderr
    assert len(done.stderr.strip().splitlines()) == 1 and not (tmp_path / "z.pt").exists()
