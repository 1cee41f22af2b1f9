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


def test_a_restart_line_timed_with_its_start_up_is_left_out(tmp_path: Path) -> None:
    """A run stopped at step 105 and resumed: its line at step 106 timed one step with the
    compilation (0.02 images/s) and must not count as 6 steps at that speed (20 minutes)."""
    rows = [(1, 0.01), (50, 5.0), (100, 5.0), (106, 0.02), (150, 8.0), (200, 8.0)]
    log = tmp_path / "log.jsonl"
    log.write_text("".join(json.dumps({"step": s, "images_per_s": r, IMAGES_PER_STEP: 4, "total": 1.0}) + "\n"
                           for s, r in rows) + json.dumps({"step": 200, "val": {"abs_rel": 0.1}}) + "\n")
    read = read_run_log(log)
    seconds = 49 * 4 / 5.0 + 50 * 4 / 5.0 + 44 * 4 / 8.0 + 50 * 4 / 8.0  # 1-50, 50-100, 106-150, 150-200; not 100-106
    assert read.minutes == pytest.approx(seconds / 60, rel=1e-12)
    assert read.images_per_s == pytest.approx(6.5)  # the median of 5, 5, 8, 8
    assert read.last_step == 200 and read.validations[0].minutes == pytest.approx(seconds / 60, rel=1e-12)
