"""The reader of a run's log.jsonl: a real training run's log records its images per step, and
the minutes and speed come from them; a log written before they were logged takes the batch."""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest

from undemon.train.config import TrainConfig
from undemon.train.run_log import IMAGES_PER_STEP, read_run_log
from undemon.train.trainer import Trainer


@pytest.fixture(scope="module")
def run_log(tiny_kitti_raw: Path, tmp_path_factory: pytest.TempPathFactory) -> Path:
    cfg = TrainConfig(height=128, width=256, width_mult=1 / 16, min_channels=4, batch_size=2, steps=3, log_every=1,
                      val_every=2, val_max_samples=2, checkpoint_every=100, device="cpu", threads=1).validate()
    run = tmp_path_factory.mktemp("run_log") / "run"
    Trainer(cfg, tiny_kitti_raw, run, log=lambda _: None).run()
    return run / "log.jsonl"


def _records(log: Path) -> list[dict]:
    return [json.loads(line) for line in log.read_text().splitlines()]


def test_the_minutes_and_speed_come_from_the_logged_images_per_step(run_log: Path) -> None:
    records = _records(run_log)
    steps = {r["step"]: r for r in records if "total" in r}
    assert sorted(steps) == [1, 2, 3] and {r[IMAGES_PER_STEP] for r in steps.values()} == {2}
    log = read_run_log(run_log)
    # step 1 (start-up) is left out; steps 2 and 3 last 2 images / their images/s each
    seconds = [2 / steps[s]["images_per_s"] for s in (2, 3)]
    assert log.last_step == 3
    assert log.minutes == pytest.approx(sum(seconds) / 60, rel=1e-12)
    assert log.images_per_s == pytest.approx((steps[2]["images_per_s"] + steps[3]["images_per_s"]) / 2)
    assert [v.step for v in log.validations] == [2, 3]
    assert log.validations[0].minutes == pytest.approx(seconds[0] / 60, rel=1e-12)
    assert log.validations[1].minutes == pytest.approx(log.minutes, rel=1e-12)
    assert math.isfinite(log.validations[1].metrics["abs_rel"])
    # the log's own images per step win over a batch given for older logs
    assert read_run_log(run_log, batch=8) == log


def test_a_log_without_images_per_step_takes_the_batch(run_log: Path, tmp_path: Path) -> None:
    old = tmp_path / "log.jsonl"
    old.write_text("".join(json.dumps({k: v for k, v in r.items() if k != IMAGES_PER_STEP}) + "\n"
                           for r in _records(run_log)))
    with pytest.raises(ValueError, match=f"{old}: line .* does not record its {IMAGES_PER_STEP}.*batch size"):
        read_run_log(old)
    assert read_run_log(old, batch=2) == read_run_log(run_log)
    assert read_run_log(old, batch=4).minutes == pytest.approx(2 * read_run_log(run_log).minutes, rel=1e-12)
