"""Sinks: where a run's results go, one ``write(frame, result)`` per frame in order, ``end(tail)``
when the run completed, then ``close()``.

The job runner (``undemon.runtime.job``) calls every sink of a run on its writer thread, in the
order given, frame after frame, then ``end`` once with what only the end of the source gives (None
for depth; a sequence's last poses); ``close`` once at the end (also after an error or an
interrupt, when ``end`` was not called).
Each file is written atomically (``undemon.atomic``, through the leaf writers of
``undemon.runtime.writers``): a failing or interrupted write leaves no partial file.

Depth (``undemon-infer depth --save``): ``NpySink``, ``Depth16Sink``, ``ColorSink``, ``PlySink``
(``depth_sinks`` builds them from the ``--save`` kinds), wrapped in ``RecordedSinks`` (the record
of the input behind the outputs, ``undemon.formats.prediction_source``); ``InvalidPixels`` counts and
reports the pixels without a depth. The sinks of a sequence's motion: ``undemon.runtime.pose_sinks``.

A new output (a bag writer, a queue to another process) is one more class with ``write`` and
``close`` and its test in ``tests/runtime/test_sinks.py``; the runner does not change.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any, Protocol

from undemon.formats.prediction_source import forget_source, write_source
from undemon.runtime.depth import DepthResult
from undemon.runtime.image import to_rgb8
from undemon.runtime.sources import Frame
from undemon.runtime.writers import (
    DEFAULT_SAVE,
    SAVE_KINDS,
    SUFFIXES,
    output_names,
    write_color,
    write_depth16,
    write_depth_npy,
    write_point_cloud,
)

__all__ = ["Sink", "FileSink", "NpySink", "Depth16Sink", "ColorSink", "PlySink", "RecordedSinks", "InvalidPixels",
           "depth_sinks", "first_output_name"]


class Sink(Protocol):
    """Takes each frame's result in order; ``end`` when the run completed; ``close`` once when it ends."""

    def write(self, frame: Frame, result: Any) -> None:
        """Write (or send) the result of ``frame``."""
        ...

    def end(self, tail: Any) -> None:
        """The run completed: ``tail`` is the estimator's result after the last frame (or None)."""
        ...

    def close(self) -> None:
        """The run has ended (also after an error or an interrupt): flush, release."""
        ...


class FileSink:
    """One file per frame, ``OUT/NAME + suffix``, written atomically by ``save(path, frame, result)``."""

    suffix = ""

    def __init__(self, out_dir: Path) -> None:
        self.out_dir = Path(out_dir)

    def path(self, frame: Frame) -> Path:
        """The file written for ``frame``."""
        return self.out_dir / f"{frame.name}{self.suffix}"

    def write(self, frame: Frame, result: DepthResult) -> None:
        """Write the frame's file."""
        self.save(self.path(frame), frame, result)

    def save(self, path: Path, frame: Frame, result: DepthResult) -> None:
        """Write ``path`` atomically."""
        raise NotImplementedError

    def end(self, tail: Any) -> None:
        """Nothing more: each file is complete when ``write`` returns."""

    def close(self) -> None:
        """Nothing to release: each file is complete when ``write`` returns."""


class NpySink(FileSink):
    """``NAME_depth.npy``: float32 (H, W) metres, NaN where invalid."""

    suffix = SUFFIXES["npy"]

    def save(self, path: Path, frame: Frame, result: DepthResult) -> None:
        """The depth map as ``.npy``."""
        write_depth_npy(path, result)


class Depth16Sink(FileSink):
    """``NAME_depth.png``: uint16 (H, W) metres x 256 (KITTI), 0 where invalid."""

    suffix = SUFFIXES["depth16"]

    def save(self, path: Path, frame: Frame, result: DepthResult) -> None:
        """The depth map as a KITTI 16-bit PNG."""
        write_depth16(path, result)


class ColorSink(FileSink):
    """``NAME_disp.jpg``: the disparity in colour (magma, ``colorize_disparity``), for viewing."""

    suffix = SUFFIXES["color"]

    def save(self, path: Path, frame: Frame, result: DepthResult) -> None:
        """The colour view as JPEG."""
        write_color(path, result)


class PlySink(FileSink):
    """``NAME.ply``: coloured point cloud in camera coordinates (metres), every ``stride``-th row
    and column; colours from the frame's image (RGB uint8)."""

    suffix = SUFFIXES["ply"]

    def __init__(self, out_dir: Path, stride: int = 1) -> None:
        super().__init__(out_dir)
        self.stride = int(stride)

    def save(self, path: Path, frame: Frame, result: DepthResult) -> None:
        """The point cloud as binary PLY."""
        rgb = to_rgb8(frame.image) if frame.image is not None else None
        write_point_cloud(path, result, rgb, self.stride)


_KINDS: dict[str, type[FileSink]] = {"npy": NpySink, "depth16": Depth16Sink, "color": ColorSink, "ply": PlySink}


class RecordedSinks:
    """``sinks`` with the record of the input behind their files (``.undemon-sources/NAME.json``):
    the old record goes before they write, the new one is written after them, so that a record
    never names an image whose outputs are not all there."""

    def __init__(self, out_dir: Path, sinks: Sequence[Sink]) -> None:
        self.out_dir = Path(out_dir)
        self.sinks = list(sinks)

    def write(self, frame: Frame, result: DepthResult) -> None:
        """The sinks' files of ``frame``, between the record's removal and its rewrite."""
        forget_source(self.out_dir, frame.name)
        for sink in self.sinks:
            sink.write(frame, result)
        write_source(self.out_dir, frame.name, frame.path, video_frame=frame.video_frame)

    def end(self, tail: Any) -> None:
        """The sinks' end."""
        for sink in self.sinks:
            sink.end(tail)

    def close(self) -> None:
        """Close the sinks."""
        for sink in self.sinks:
            sink.close()


class InvalidPixels:
    """Counts the pixels without a depth (non-finite or non-positive disparity) and logs each frame
    that has some, naming ``first_output(frame)`` (its first output file)."""

    def __init__(self, log: Callable[[str], None], first_output: Callable[[Frame], str]) -> None:
        self.log, self.first_output = log, first_output
        self.pixels = 0
        self.frames = 0

    def write(self, frame: Frame, result: DepthResult) -> None:
        """Count ``result``'s invalid pixels."""
        if result.n_invalid:
            self.pixels += result.n_invalid
            self.frames += 1
            self.log(f"{frame.path}: {result.n_invalid} invalid pixels (non-finite disparity) in "
                     f"{self.first_output(frame)}")

    def end(self, tail: Any) -> None:
        """Nothing more."""

    def close(self) -> None:
        """Nothing to release."""


def depth_sinks(out_dir: Path, save: Sequence[str] = DEFAULT_SAVE, ply_stride: int = 1) -> list[FileSink]:
    """The file sinks of the ``save`` kinds (``undemon.runtime.writers.SAVE_KINDS``), in that order."""
    return [PlySink(out_dir, ply_stride) if kind == "ply" else _KINDS[kind](out_dir)
            for kind in SAVE_KINDS if kind in save]


def first_output_name(save: Sequence[str]) -> Callable[[Frame], str]:
    """``frame -> its first output file's name`` for the ``save`` kinds."""
    return lambda frame: output_names(frame.name, save)[0]
