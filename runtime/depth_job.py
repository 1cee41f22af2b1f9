"""``undemon-infer depth`` as a library call: many images / videos -> depth files in one folder.

The run is the job runner's (``undemon.runtime.job.run_job``): frames from the inputs
(``undemon.runtime.sources.Inputs``), the depth network (``undemon.runtime.estimators.DepthFrames``),
the ``--save`` kinds' sinks with the record of each output's input (``undemon.runtime.sinks``). Decoding and
preprocessing run on ``decode_workers()`` prefetch threads, depth (resized to the image, metres)
is written on a writer thread: the main thread only runs the network, which is rarely kept waiting.
"""

from __future__ import annotations

import re
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path

from undemon.errors import BadInputError
from undemon.runtime.depth import DepthEstimator
from undemon.runtime.estimators import DepthFrames
from undemon.runtime.intrinsics import CameraFlags
from undemon.runtime.job import JobSummary, run_job
from undemon.runtime.sinks import InvalidPixels, RecordedSinks, Sink, depth_sinks, first_output_name
from undemon.runtime.sources import CameraRule, FrameSource, InputItem, Inputs
from undemon.runtime.writers import DEFAULT_SAVE, output_names

__all__ = ["DepthJobSummary", "plan_outputs", "run_depth_job", "DECODE_WORKERS", "decode_workers"]

#: threads decoding and resizing images ahead of the network (a video decodes on one): see
#: ``decode_workers``
DECODE_WORKERS = 2


def decode_workers(cores: int | None = None) -> int:
    """Decoding threads of a folder run on ``cores`` cores (default: this machine's): 1 on 2 cores,
    beside the network's and the writer's threads (faster on 2 cores than 2 decoding threads:
    ``benchmarks/runtime-2026-12-15/pipeline_threads_depth.txt``), ``DECODE_WORKERS`` from 3 cores on."""
    from undemon.runtime.session import default_threads

    return 1 if (default_threads() if cores is None else int(cores)) <= 2 else DECODE_WORKERS


@dataclass
class DepthJobSummary(JobSummary):
    """Totals of a depth run: the runner's, and the pixels without a depth."""

    invalid_pixels: int = 0
    images_with_invalid: int = 0


def plan_outputs(items: Sequence[InputItem], out_dir: Path, save: Sequence[str] = DEFAULT_SAVE,
                 mcap: Path | None = None) -> None:
    """Refuse runs that would overwrite an input or write two inputs to the same names.

    ``save``: the kinds written per frame (none: only ``mcap``, the run's MCAP file, if any).

    Raises:
        BadInputError: two inputs share a stem, or an output would replace an input file (or,
            for ``mcap``, lie inside an input folder).
    """
    if mcap is not None:
        target = mcap.resolve()
        for item in items:
            source = item.path.resolve()
            if target == source or source in target.parents:
                raise BadInputError(f"{mcap}: is (or lies inside) the input {item.path}; choose another --mcap")
    if not save:
        return
    stems: dict[str, Path] = {}
    for item in items:
        stem = item.path.stem
        if stem in stems:
            raise BadInputError(f"{item.path} and {stems[stem]} would write the same outputs ({output_names(stem)[0]}, "
                                f"...) in {out_dir}; rename one or run them separately")
        stems[stem] = item.path
    out = out_dir.resolve()
    inputs_here = {i.path.resolve().name: i.path for i in items if i.path.resolve().parent == out}
    if not inputs_here:
        return
    suffixes = "|".join(re.escape(n[len("x"):]) for n in output_names("x", save))
    for item in items:
        stem = re.escape(item.path.stem) + (r"_\d{6}" if item.is_video else "")
        pattern = re.compile(f"^{stem}({suffixes})$")
        for name, path in inputs_here.items():
            if pattern.match(name):
                raise BadInputError(f"{path}: is an input and would be overwritten by the outputs of "
                                    f"{item.path} in {out_dir}; choose another --out")


def run_depth_job(inputs: FrameSource | Sequence[InputItem], out_dir: Path, estimator: DepthEstimator, *,
                  flags: CameraFlags | None = None, save: Sequence[str] = DEFAULT_SAVE, ply_stride: int = 1,
                  skip_bad: bool = False, log: Callable[[str], None] = lambda _m: None,
                  wrap: Callable[[Iterable, int], Iterable] | None = None, mcap: Path | None = None) -> DepthJobSummary:
    """Estimate and write depth for every image and video frame of ``inputs`` into ``out_dir``.

    ``inputs``: a frame source (``undemon.runtime.sources``: ``Inputs``, ...; a bag,
    ``undemon.runtime.bag``) or input items; ``save``: the outputs per image
    (``undemon.runtime.writers.SAVE_KINDS``; empty: none); ``mcap``: also every frame's depth and
    camera into this one ROS 2 MCAP file (``undemon.runtime.mcap_sink``), which appears only when
    the run completes.

    ``log`` gets a line the first time each camera source is used (and for images with invalid
    pixels); ``wrap(iterable, total)`` may wrap the frame iterator (a progress bar).

    Bad input (an unreadable, truncated or oversized image, an unreadable video, intrinsics that
    do not fit an image) raises BadInputError naming the file; outputs already written stay. With
    ``skip_bad`` such an input is skipped instead: logged as ``skipped: <file>: <problem>`` and
    listed in ``summary.skipped``; BadInputError only when every input was skipped.
    """
    source = Inputs.of_items(inputs) if isinstance(inputs, Sequence) else inputs
    plan_outputs(source.items(), out_dir, save, mcap)
    invalid = InvalidPixels(log, first_output_name(save) if save else lambda frame: f"{mcap} ({frame.name})")
    sinks: list[Sink] = [RecordedSinks(out_dir, depth_sinks(out_dir, save, ply_stride))] if save else []
    sinks.append(invalid)
    if mcap is not None:  # renamed into place by its end, when the run completed
        from undemon.runtime.mcap_sink import McapDepthSink

        sinks.append(McapDepthSink(mcap))
    summary = DepthJobSummary()
    try:
        run_job(source, DepthFrames(estimator), sinks, CameraRule(flags, estimator.metadata.camera), skip_bad=skip_bad,
                workers=decode_workers(), log=log, wrap=wrap, summary=summary)
    finally:
        summary.invalid_pixels, summary.images_with_invalid = invalid.pixels, invalid.frames
    return summary
