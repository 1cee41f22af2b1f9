"""The one reader of a training run's ``log.jsonl`` (torch-free): its validations, speed and minutes.

The ``Trainer`` appends one JSON line per logged step (``step``, the loss parts with ``total``,
``learning_rate``, ``images_per_s``: the images of the steps since the previous line over their
seconds, and ``images_per_step``: batch x processes) and one per validation (``step``, ``val``:
the depth metrics). Training minutes are summed over the logged intervals, each lasting its steps
x images per step / its images/s; the first logged step (start-up and, with ``--compile-loss``,
the compilation) is left out of the minutes and of the speed, as are validations and checkpoints.
A resumed run's log goes on in the same file, and its first line after each restart is again one
step timed with its start-up: a line whose speed is under a tenth of the log's median is such a
line (start-up takes seconds to minutes, a step well under one), and is left out the same way.
"""

from __future__ import annotations

import json
import statistics
from dataclasses import dataclass
from pathlib import Path

__all__ = ["IMAGES_PER_STEP", "RunLog", "Validation", "read_run_log"]

IMAGES_PER_STEP = "images_per_step"
"""The key of a step line's images per step (batch size x processes); logs written before it lack it."""


@dataclass(frozen=True)
class Validation:
    """One validation: its ``step``, the training ``minutes`` before it and its depth ``metrics``."""

    step: int
    minutes: float
    metrics: dict[str, float]


@dataclass(frozen=True)
class RunLog:
    """A run's log: ``validations`` in log order, the ``last_step`` trained, the median
    ``images_per_s`` of its intervals (NaN without one) and its training ``minutes``."""

    validations: tuple[Validation, ...]
    last_step: int
    images_per_s: float
    minutes: float


def read_run_log(path: str | Path, batch: int | None = None) -> RunLog:
    """Read ``path`` (a ``log.jsonl``). Each interval's images per step come from its line;
    ``batch`` (images per step) is used only for lines without them (logs written before).

    Raises:
        ValueError: a line is not JSON, or a line without images per step needs them and no
            ``batch`` is given.
    """
    path = Path(path)
    records = []
    for number, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1):
        if not line.strip():
            continue
        try:
            records.append((number, json.loads(line)))
        except ValueError as exc:
            raise ValueError(f"{path}: line {number} is not JSON ({exc})") from None
    speeds = [float(rec.get("images_per_s") or 0.0) for _, rec in records if "total" in rec][1:]
    speeds = [rate for rate in speeds if rate > 0]
    floor = statistics.median(speeds) / 10 if speeds else 0.0  # slower: a start's first step (start-up)
    validations, rates = [], []
    last, seconds = 0, 0.0
    for number, rec in records:
        if "val" in rec:
            validations.append(Validation(int(rec["step"]), seconds / 60, rec["val"]))
        elif "total" in rec:
            step = int(rec["step"])
            rate = float(rec.get("images_per_s") or 0.0)
            if last > 0 and rate > floor and step > last:
                per_step = rec.get(IMAGES_PER_STEP, batch)
                if per_step is None:
                    raise ValueError(f"{path}: line {number} does not record its {IMAGES_PER_STEP} (a log "
                                     f"written before it was logged): give the run's batch size")
                rates.append(rate)
                seconds += (step - last) * int(per_step) / rate
            last = max(last, step)
    return RunLog(tuple(validations), last, statistics.median(rates) if rates else float("nan"), seconds / 60)
