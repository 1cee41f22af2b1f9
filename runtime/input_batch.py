"""A batch of depth inputs -> one outcome per input (a cluster's unit of work).

``run_input_batch`` runs ``undemon-infer depth``'s own pipeline on a few inputs (the job runner,
``undemon.runtime.job.run_job``, with ``DepthFrames`` and the ``--save`` kinds' sinks wrapped in
``RecordedSinks``: the same files, byte for byte, as a local run, each written atomically, the
record of the input last) and says per input what became of it (``InputOutcome``): the files it
wrote, ``done`` or ``failed`` with the one-line problem of a bad input (as ``--skip-bad`` skips
it), its wall time. A bad input never stops the batch; a problem that is not the input's (the
disk full, an unwritable folder) is raised as it is.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from undemon.errors import BadInputError
from undemon.runtime.depth import DepthEstimator, DepthResult
from undemon.runtime.depth_job import decode_workers
from undemon.runtime.estimators import DepthFrames
from undemon.runtime.intrinsics import CameraFlags
from undemon.runtime.job import JobSummary, run_job
from undemon.runtime.sinks import InvalidPixels, RecordedSinks, depth_sinks, first_output_name
from undemon.runtime.sources import CameraRule, Frame, InputItem, Inputs
from undemon.runtime.writers import output_names

__all__ = ["InputOutcome", "BatchResult", "run_input_batch"]


@dataclass
class InputOutcome:
    """What became of one input.

    Attributes:
        input: the input file as given.
        outputs: the names of the files written for it in the output folder (a video: every frame's).
        status: "done" or "failed".
        error: the one-line problem of a failed input, else None.
        milliseconds: its wall time in the pipeline: from the previous input's last file to its own.
        frames: frames written (1 for an image; a video's frames).
        invalid_pixels: pixels without a depth in its outputs.
    """

    input: str
    outputs: list[str] = field(default_factory=list)
    status: str = "done"
    error: str | None = None
    milliseconds: float = 0.0
    frames: int = 0
    invalid_pixels: int = 0


@dataclass
class BatchResult:
    """A batch's outcomes (in input order), its network time (seconds) and its log lines."""

    outcomes: list[InputOutcome]
    model_seconds: float = 0.0
    log: list[str] = field(default_factory=list)


class _PerInput:
    """A sink that tallies each input's files and time (after the files and their record are written)."""

    def __init__(self, outcomes: dict[Path, InputOutcome], save: Sequence[str]) -> None:
        self.outcomes, self.save = outcomes, tuple(save)
        self.last = time.perf_counter()

    def write(self, frame: Frame, result: DepthResult) -> None:
        """Count the frame's files for its input."""
        outcome = self.outcomes[frame.path]
        outcome.outputs += output_names(frame.name, self.save)
        outcome.frames += 1
        outcome.invalid_pixels += result.n_invalid
        now = time.perf_counter()
        outcome.milliseconds += 1000.0 * (now - self.last)
        self.last = now

    def end(self, tail: Any) -> None:
        """Nothing more."""

    def close(self) -> None:
        """Nothing to release."""


def run_input_batch(items: Sequence[InputItem], out_dir: Path, estimator: DepthEstimator, *,
                    flags: CameraFlags | None = None, save: Sequence[str] = ("npy", "color"),
                    ply_stride: int = 1, workers: int | None = None) -> BatchResult:
    """Estimate and write depth for ``items`` into ``out_dir``; one ``InputOutcome`` per item.

    The caller planned the outputs (``undemon.runtime.depth_job.plan_outputs`` over all inputs).
    ``workers``: decoding threads [``decode_workers()``]. Raises only what is not an input's
    problem (``OutputError``: the disk is full, say).
    """
    log: list[str] = []
    outcomes = {Path(i.path): InputOutcome(str(i.path)) for i in items}
    tally = _PerInput(outcomes, save)
    sinks = [RecordedSinks(out_dir, depth_sinks(out_dir, save, ply_stride)),
             InvalidPixels(log.append, first_output_name(save)), tally]
    summary = JobSummary()
    rule = CameraRule(flags, estimator.metadata.camera)
    try:
        run_job(Inputs.of_items(list(items)), DepthFrames(estimator), sinks, rule, skip_bad=True,
                workers=decode_workers() if workers is None else workers, log=log.append, summary=summary)
        problem = None
    except BadInputError as exc:  # every input skipped, or flags that fit no image: the rest failed alike
        problem = str(exc)
    for path, reason in summary.skipped:
        _fail(outcomes[Path(path)], reason)
    if problem is not None:
        for outcome in outcomes.values():
            if outcome.status == "done" and not outcome.frames:
                _fail(outcome, problem)
    lines = [ln for ln in log if not ln.startswith("skipped: ")]  # the outcomes say it
    return BatchResult(list(outcomes.values()), summary.model_seconds, lines)


def _fail(outcome: InputOutcome, reason: str) -> None:
    outcome.status, outcome.error = "failed", reason
