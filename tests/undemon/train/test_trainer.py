"""Trainer: real steps on tiny synthetic data lower the loss; resume equals an uninterrupted run."""

from __future__ import annotations

import json
import time
from pathlib import Path

import pytest
import torch

from undemon.data.kitti_layout import find_snippets
from undemon.data.snippets import StereoSnippets
from undemon.errors import BadInputError
from undemon.train.checkpoint import load_checkpoint
from undemon.train.config import TrainConfig
from undemon.train.trainer import Trainer

TINY = dict(height=128, width=256, width_mult=1 / 16, min_channels=4, batch_size=2, lr=1e-3, val_every=1000,
            checkpoint_every=2, log_every=1, device="cpu", threads=1)


def tiny_config(**kw) -> TrainConfig:
    return TrainConfig(**{**TINY, **kw}).validate()


def fixed_batch_loss(trainer: Trainer, batch: dict) -> float:
    with torch.no_grad():
        total, _ = trainer._forward_loss(batch)
    return float(total)


def test_training_steps_lower_the_loss(tiny_kitti_raw: Path, tmp_path: Path) -> None:
    trainer = Trainer(tiny_config(steps=25, augment=False), tiny_kitti_raw, tmp_path / "run", log=lambda _: None)
    data = StereoSnippets(find_snippets(tiny_kitti_raw, 3, "train"), 128, 256)
    batch = {k: torch.stack([data[i][k] for i in range(2)]) for k in ("left", "right", "K", "baseline")}
    disp0 = [p.detach().clone() for p in trainer.disp_net.parameters()]
    pose0 = [p.detach().clone() for p in trainer.pose_net.parameters()]
    before = fixed_batch_loss(trainer, batch)
    trainer.run()
    after = fixed_batch_loss(trainer, batch)
    assert after < 0.97 * before, (before, after)
    assert any(not torch.equal(a, b) for a, b in zip(disp0, trainer.disp_net.parameters()))
    assert any(not torch.equal(a, b) for a, b in zip(pose0, trainer.pose_net.parameters()))
    log = [json.loads(line) for line in (tmp_path / "run" / "log.jsonl").read_text().splitlines()]
    losses = [r for r in log if "total" in r]
    assert [r["step"] for r in losses] == list(range(1, 26))
    assert {"total", "spatial", "temporal", "smooth", "left_right", "learning_rate"} <= set(losses[-1])
    times = [r["time"] for r in log]  # Unix seconds of every line, in order: runs compare at equal wall clock
    assert times == sorted(times) and abs(times[-1] - time.time()) < 600
    state = load_checkpoint(tmp_path / "run" / "last.pt")
    assert state["step"] == 25 and state["baseline_m"] == pytest.approx(0.54, rel=1e-6)
    assert state["camera"]["width"] == 256


@pytest.mark.parametrize("precision", ["fp32", "bf16"])
def test_resume_equals_uninterrupted_run(tiny_kitti_raw: Path, tmp_path: Path, precision: str) -> None:
    cfg = dict(steps=6, augment=True, precision=precision)
    full = Trainer(tiny_config(**cfg), tiny_kitti_raw, tmp_path / "full", log=lambda _: None)
    full.run()
    first = Trainer(tiny_config(**cfg), tiny_kitti_raw, tmp_path / "split", log=lambda _: None)
    first.run(stop_at=3)
    assert load_checkpoint(tmp_path / "split" / "last.pt")["step"] == 3
    resumed = Trainer(tiny_config(**cfg), tiny_kitti_raw, tmp_path / "split", resume=True, log=lambda _: None)
    assert resumed.step == 3 and resumed.cfg.precision == precision
    assert resumed.amp_dtype == (torch.bfloat16 if precision == "bf16" else None)
    resumed.run()
    assert resumed.step == 6
    assert resumed.optimizer.param_groups[0]["lr"] == full.optimizer.param_groups[0]["lr"]
    for net in ("disp_net", "pose_net"):
        a, b = getattr(full, net).state_dict(), getattr(resumed, net).state_dict()
        for key in a:
            torch.testing.assert_close(a[key], b[key], rtol=0, atol=1e-6)


def test_lr_schedule_halves_at_three_and_four_fifths(tiny_kitti_raw: Path, tmp_path: Path) -> None:
    trainer = Trainer(tiny_config(steps=10, lr=1e-3, checkpoint_every=100), tiny_kitti_raw, tmp_path / "r",
                      log=lambda _: None)
    lrs = []
    for _ in range(10):
        lrs.append(trainer.optimizer.param_groups[0]["lr"])
        trainer.optimizer.step()  # no gradients: changes nothing, keeps the step order torch expects
        trainer.scheduler.step()
    assert lrs[:6] == [1e-3] * 6 and lrs[6:8] == [5e-4] * 2 and lrs[8:] == [2.5e-4] * 2


def test_not_a_kitti_folder_is_a_clear_error(tmp_path: Path) -> None:
    (tmp_path / "photos").mkdir()
    with pytest.raises(BadInputError, match="not a KITTI layout"):
        Trainer(tiny_config(steps=2), tmp_path / "photos", tmp_path / "run", log=lambda _: None)


def test_resume_with_a_new_total_moves_the_halvings(tiny_kitti_raw: Path, tmp_path: Path) -> None:
    run = tmp_path / "r"
    first = Trainer(tiny_config(steps=100, lr=1e-3, checkpoint_every=100), tiny_kitti_raw, run, log=lambda _: None)
    first.run(stop_at=2)
    resumed = Trainer(tiny_config(), tiny_kitti_raw, run, resume=True, resume_steps=5, log=lambda _: None)
    assert resumed.step == 2 and resumed.cfg.steps == 5
    lrs = []
    for _ in range(3):
        lrs.append(resumed.optimizer.param_groups[0]["lr"])
        resumed.optimizer.step()
        resumed.scheduler.step()
    # 3/5 and 4/5 of 5 steps: halved at step 3 and again at 4 (not at 60 and 80 of the old total)
    assert lrs == pytest.approx([1e-3, 5e-4, 2.5e-4])


def test_step_line_names_the_terms_apart_and_prints_small_values() -> None:
    from undemon.train.trainer import format_step_line

    parts = {"total": 2.5, "spatial": 1.2, "temporal": 1.28, "smooth": 3.5e-05, "left_right": 0.0161}
    line = format_step_line(40, 4000, parts, 6.0, 1e-4, 4)
    assert "smooth 3.5e-05" in line and "left_right 0.0161" in line  # not 0.0000, not "lr"
    assert "learning rate 0.0001" in line and " lr " not in line
    assert "6.0 img/s" in line and "eta 44.0 min" in line
    first = format_step_line(1, 4000, parts, 0.01, 1e-4, 4, first_step_s=151.7)
    assert "first step 151.7 s" in first and "eta" not in first


def test_precision_auto_follows_the_cpu_flags() -> None:
    from undemon.train.precision import resolve_autocast_dtype

    cpu = torch.device("cpu")
    assert resolve_autocast_dtype("auto", cpu, cpu_flags=("amx_bf16",)) == torch.bfloat16
    assert resolve_autocast_dtype("auto", cpu, cpu_flags=("avx512_bf16",)) == torch.bfloat16
    assert resolve_autocast_dtype("auto", cpu, cpu_flags=()) is None
    assert resolve_autocast_dtype("fp32", cpu, cpu_flags=("amx_bf16",)) is None
    assert resolve_autocast_dtype("bf16", cpu, cpu_flags=()) == torch.bfloat16
    with pytest.raises(BadInputError, match="--precision"):
        resolve_autocast_dtype("fp16", cpu)


def test_stereo_warmup_keeps_the_pose_net_still_until_the_temporal_loss_joins(tiny_kitti_raw: Path,
                                                                             tmp_path: Path) -> None:
    trainer = Trainer(tiny_config(steps=4, stereo_warmup=0.5, augment=False), tiny_kitti_raw, tmp_path / "run",
                      log=lambda _: None)
    pose0 = [p.detach().clone() for p in trainer.pose_net.parameters()]
    trainer.run(stop_at=2)
    assert all(torch.equal(a, b) for a, b in zip(pose0, trainer.pose_net.parameters()))
    trainer.run()
    assert any(not torch.equal(a, b) for a, b in zip(pose0, trainer.pose_net.parameters()))
    log = [json.loads(line) for line in (tmp_path / "run" / "log.jsonl").read_text().splitlines()]
    temporal = {r["step"]: r["temporal"] for r in log if "temporal" in r}
    assert temporal[1] == temporal[2] == 0.0 and temporal[3] > 0 and temporal[4] > 0


def test_compiling_the_loss_is_announced_before_the_first_step(tiny_kitti_raw: Path, tmp_path: Path) -> None:
    """torch.compile runs inside the first step (minutes): the run says so before it starts. The
    log callback stops the run at that line, so the test does not pay for the compilation."""

    class Seen(Exception):
        pass

    lines: list[str] = []

    def log(message: str) -> None:
        lines.append(message)
        if message.startswith("compiling the loss"):
            raise Seen

    trainer = Trainer(tiny_config(steps=2, compile_loss=True), tiny_kitti_raw, tmp_path / "run", log=log)
    with pytest.raises(Seen):
        trainer.run()
    assert trainer.step == 0 and lines[0].startswith("training ") and "first step takes a few minutes" in lines[1]
    assert not any(line.startswith("step ") for line in lines)


def test_wide_colour_augmentation_trains_and_is_kept_on_resume(tiny_kitti_raw: Path, tmp_path: Path) -> None:
    trainer = Trainer(tiny_config(steps=2, colour_augment="wide"), tiny_kitti_raw, tmp_path / "run", log=lambda _: None)
    paper = Trainer(tiny_config(steps=2), tiny_kitti_raw, tmp_path / "paper", log=lambda _: None)
    assert trainer.train_set.wide_colours and not paper.train_set.wide_colours
    differs = [not torch.equal(trainer.train_set[i]["left"], paper.train_set[i]["left"])
               for i in range(len(trainer.train_set))]
    assert any(differs)  # about three snippets in four get a contrast or saturation change
    trainer.run()
    assert load_checkpoint(tmp_path / "run" / "last.pt")["config"]["colour_augment"] == "wide"
    resumed = Trainer(tiny_config(steps=3), tiny_kitti_raw, tmp_path / "run", resume=True, log=lambda _: None)
    assert resumed.cfg.colour_augment == "wide" and resumed.train_set.wide_colours


def test_sharpness_augmentation_trains_and_is_kept_on_resume(tiny_kitti_raw: Path, tmp_path: Path) -> None:
    trainer = Trainer(tiny_config(steps=2, sharpness_augment=True), tiny_kitti_raw, tmp_path / "run",
                      log=lambda _: None)
    plain = Trainer(tiny_config(steps=2), tiny_kitti_raw, tmp_path / "plain", log=lambda _: None)
    assert trainer.train_set.sharpness and not plain.train_set.sharpness
    differs = [not torch.equal(trainer.train_set[i]["left"], plain.train_set[i]["left"])
               for i in range(len(trainer.train_set))]
    assert any(differs) and not all(differs)  # half the snippets are blurred or sharpened
    trainer.run()
    assert load_checkpoint(tmp_path / "run" / "last.pt")["config"]["sharpness_augment"] is True
    resumed = Trainer(tiny_config(steps=3), tiny_kitti_raw, tmp_path / "run", resume=True, log=lambda _: None)
    assert resumed.cfg.sharpness_augment and resumed.train_set.sharpness


def test_grey_augmentation_trains_and_is_kept_on_resume(tiny_kitti_raw: Path, tmp_path: Path) -> None:
    trainer = Trainer(tiny_config(steps=2, grey_augment=1.0), tiny_kitti_raw, tmp_path / "run", log=lambda _: None)
    sample = trainer.train_set[0]["left"]  # [n, 3, H, W]: every snippet grey at a share of 1
    assert torch.equal(sample[:, 0], sample[:, 1]) and torch.equal(sample[:, 1], sample[:, 2])
    trainer.run()
    assert load_checkpoint(tmp_path / "run" / "last.pt")["config"]["grey_augment"] == 1.0
    resumed = Trainer(tiny_config(steps=3), tiny_kitti_raw, tmp_path / "run", resume=True, log=lambda _: None)
    assert resumed.cfg.grey_augment == 1.0 and resumed.train_set.grey == 1.0
    with pytest.raises(BadInputError, match=r"--grey-augment must be a share in \[0, 1\], got 1.5"):
        tiny_config(steps=2, grey_augment=1.5)


def test_fewer_loss_scales_leave_the_coarse_disparities_out_of_the_loss(tiny_kitti_raw: Path, tmp_path: Path) -> None:
    trainer = Trainer(tiny_config(steps=1, loss_scales=2), tiny_kitti_raw, tmp_path / "run", log=lambda _: None)
    assert trainer.loss_fn.weights.num_scales == 2
    batch = next(trainer._batches())
    disps = [torch.full((2, 2, 128 // 2**s, 256 // 2**s), 0.03, requires_grad=True) for s in range(4)]
    total, _ = trainer.loss_fn(disps, batch, None)
    total.backward()
    assert all(d.grad.abs().sum() > 0 for d in disps[:2]) and all(d.grad is None for d in disps[2:])
    trainer.run()
    assert load_checkpoint(tmp_path / "run" / "last.pt")["config"]["loss_scales"] == 2
    with pytest.raises(BadInputError, match="--loss-scales must be 1, 2, 3 or 4"):
        tiny_config(steps=2, loss_scales=5)
