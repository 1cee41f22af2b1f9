"""``undemon-infer depth`` as a library call: many images / videos -> depth files in one folder.

Decoding and preprocessing run on ``decode_workers()`` prefetch threads; the network's output is
turned into depth (resized to the image, metres) and written on a writer thread
(``undemon.runtime.pipeline``): the main thread only runs the network, which is rarely kept waiting.
"""

from __future__ import annotations

import re
import time
from collections.abc import Callable, Iterable, Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from undemon.camera import Camera
from undemon.errors import BadInputError
from undemon.eval.prediction_source import forget_source, write_source
from undemon.runtime.depth import DepthEstimator
from undemon.runtime.image import read_image, to_rgb8
from undemon.runtime.inputs import InputItem, VideoReader
from undemon.runtime.intrinsics import CameraFlags, camera_log_lines, resolve_camera
from undemon.runtime.pipeline import (IO_OPENCV_THREADS, BackgroundWriter, Prefetch, opencv_threads,
                                      sigterm_as_interrupt)
from undemon.runtime.writers import DEFAULT_SAVE, output_names, write_depth_outputs

__all__ = ["DepthJobSummary", "plan_outputs", "count_frames", "run_depth_job", "DECODE_WORKERS", "decode_workers"]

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
class DepthJobSummary:
    """Totals of a depth run."""

    images: int = 0
    seconds: float = 0.0
    model_seconds: float = 0.0
    invalid_pixels: int = 0
    images_with_invalid: int = 0
    cameras: dict[str, int] = field(default_factory=dict)
    #: (input, problem) of each input skipped as bad input (``skip_bad``)
    skipped: list[tuple[Path, str]] = field(default_factory=list)

    @property
    def mean_ms(self) -> float:
        """Mean wall time per image (read, infer, write) in milliseconds."""
        return 1000.0 * self.seconds / max(self.images, 1)

    @property
    def mean_model_ms(self) -> float:
        """Mean wall time in the network per image in milliseconds (depth conversion and writing
        run beside it, on the writer thread)."""
        return 1000.0 * self.model_seconds / max(self.images, 1)


def plan_outputs(items: Sequence[InputItem], out_dir: Path, save: Sequence[str] = DEFAULT_SAVE) -> None:
    """Refuse runs that would overwrite an input or write two inputs to the same names.

    Raises:
        BadInputError: two inputs share a stem, or an output would replace an input file.
    """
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


def count_frames(items: Sequence[InputItem], skip_bad: bool = False) -> int:
    """Images plus the (estimated) frames of the videos (unreadable videos: 1 with ``skip_bad``)."""
    total = 0
    for item in items:
        if not item.is_video:
            total += 1
            continue
        try:
            total += VideoReader(item.path).frame_count
        except BadInputError:
            if not skip_bad:
                raise
            total += 1
    return total


def _frames(items: Sequence[InputItem], skip_bad: bool = False
            ) -> Iterator[tuple[Path, str, np.ndarray | BadInputError | None]]:
    """(input, output stem, frame) per image or video frame; frame None: an image file still to read;
    a BadInputError: a video that cannot be read (``skip_bad``)."""
    for item in items:
        if item.is_video:
            try:
                for i, frame in enumerate(VideoReader(item.path)):
                    yield item.path, f"{item.path.stem}_{i:06d}", frame
            except BadInputError as exc:
                if not skip_bad:
                    raise
                yield item.path, item.path.stem, exc
        else:
            yield item.path, item.path.stem, None


def run_depth_job(items: Sequence[InputItem], out_dir: Path, estimator: DepthEstimator, *,
                  flags: CameraFlags | None = None, save: Sequence[str] = DEFAULT_SAVE, ply_stride: int = 1,
                  skip_bad: bool = False, log: Callable[[str], None] = lambda _m: None,
                  wrap: Callable[[Iterable, int], Iterable] | None = None) -> DepthJobSummary:
    """Estimate and write depth for every image and video frame of ``items`` into ``out_dir``.

    ``save``: the outputs per image (``undemon.runtime.writers.SAVE_KINDS``).

    ``log`` gets a line the first time each camera source is used (and for images with invalid
    pixels); ``wrap(iterable, total)`` may wrap the frame iterator (a progress bar).

    Bad input (an unreadable, truncated or oversized image, an unreadable video, intrinsics that
    do not fit an image) raises BadInputError naming the file; outputs already written stay. With
    ``skip_bad`` such an input is skipped instead: logged as ``skipped: <file>: <problem>`` and
    listed in ``summary.skipped``; BadInputError only when every input was skipped.
    """
    plan_outputs(items, out_dir, save)
    ply = "ply" in save
    summary = DepthJobSummary()
    start = time.perf_counter()
    fallback = estimator.metadata.camera
    total = count_frames(items, skip_bad) if wrap is not None else 0
    videos = {item.path for item in items if item.is_video}

    def load(key: tuple[Path, str, np.ndarray | BadInputError | None]
             ) -> tuple[Path, str, np.ndarray | BadInputError, np.ndarray | None]:
        path, stem, frame = key
        if isinstance(frame, BadInputError):
            return path, stem, frame, None
        try:
            image = read_image(path) if frame is None else frame
            return path, stem, image, estimator.network_input(image, name=path if frame is None else stem)
        except BadInputError as exc:
            if not skip_bad:
                raise
            return path, stem, exc, None

    def skip(path: Path, exc: BadInputError) -> None:
        summary.skipped.append((path, str(exc)))
        log(f"skipped: {exc}")

    def finish(path: Path, stem: str, disp_net: np.ndarray, image: np.ndarray, camera: Camera) -> None:
        """On the writer thread: depth at the image's size, its outputs and the record of their input
        (``undemon.eval.prediction_source``), the invalid-pixel count."""
        h, w = image.shape[:2]
        result = estimator.result(disp_net, w, h, camera)
        forget_source(out_dir, stem)
        write_depth_outputs(out_dir, stem, result, to_rgb8(image) if ply else None, save, ply_stride)
        write_source(out_dir, stem, path, video_frame=path in videos)
        if result.n_invalid:
            summary.invalid_pixels += result.n_invalid
            summary.images_with_invalid += 1
            log(f"{path}: {result.n_invalid} invalid pixels (non-finite disparity) in {output_names(stem, save)[0]}")

    workers = 1 if any(i.is_video for i in items) else decode_workers()
    with sigterm_as_interrupt(), opencv_threads(IO_OPENCV_THREADS), \
            Prefetch(_frames(items, skip_bad), load, label=lambda k: str(k[0]), workers=workers) as prefetch, \
            BackgroundWriter() as writer:
        frames: Iterable = prefetch if wrap is None else wrap(prefetch, total)
        for path, stem, image, x in frames:
            if isinstance(image, BadInputError):
                skip(path, image)
                continue
            h, w = image.shape[:2]
            try:
                camera = resolve_camera(path, w, h, flags, fallback)
            except BadInputError as exc:
                if not skip_bad or (flags is not None and flags.given):  # the flags' fault, not the file's
                    raise
                skip(path, exc)
                continue
            if camera.source not in summary.cameras:
                for line in camera_log_lines(camera):
                    log(line)
            summary.cameras[camera.source] = summary.cameras.get(camera.source, 0) + 1
            t0 = time.perf_counter()
            disp_net = estimator.run_network(x)
            summary.model_seconds += time.perf_counter() - t0
            writer.submit(finish, path, stem, disp_net, image, camera, label=f"outputs of {path}")
            summary.images += 1
    summary.seconds = time.perf_counter() - start
    if summary.images == 0 and summary.skipped:
        raise BadInputError(f"no readable input: all {len(summary.skipped)} skipped (first: {summary.skipped[0][1]})")
    return summary
