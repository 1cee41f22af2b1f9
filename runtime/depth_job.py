"""``undemon-infer depth`` as a library call: many images / videos -> depth files in one folder.

Decoding and preprocessing run on a prefetch thread and the output files are written on a writer
thread (``undemon.runtime.pipeline``), so the network on the main thread is rarely kept waiting.
"""

from __future__ import annotations

import re
import time
from collections.abc import Callable, Iterable, Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from undemon.errors import BadInputError
from undemon.runtime.depth import DepthEstimator, DepthResult
from undemon.runtime.image import read_image, to_rgb8
from undemon.runtime.inputs import InputItem, VideoReader
from undemon.runtime.intrinsics import CameraFlags, resolve_camera
from undemon.runtime.pipeline import (IO_OPENCV_THREADS, BackgroundWriter, Prefetch, opencv_threads,
                                      sigterm_as_interrupt)
from undemon.runtime.writers import output_names, write_depth_outputs

__all__ = ["DepthJobSummary", "plan_outputs", "count_frames", "run_depth_job"]

@dataclass
class DepthJobSummary:
    """Totals of a depth run."""

    images: int = 0
    seconds: float = 0.0
    model_seconds: float = 0.0
    invalid_pixels: int = 0
    images_with_invalid: int = 0
    cameras: dict[str, int] = field(default_factory=dict)

    @property
    def mean_ms(self) -> float:
        """Mean wall time per image (read, infer, write) in milliseconds."""
        return 1000.0 * self.seconds / max(self.images, 1)

    @property
    def mean_model_ms(self) -> float:
        """Mean time in the network (with post-processing) per image in milliseconds."""
        return 1000.0 * self.model_seconds / max(self.images, 1)


def plan_outputs(items: Sequence[InputItem], out_dir: Path, ply: bool) -> None:
    """Refuse runs that would overwrite an input or write two inputs to the same names.

    Raises:
        BadInputError: two inputs share a stem, or an output would replace an input file.
    """
    stems: dict[str, Path] = {}
    for item in items:
        stem = item.path.stem
        if stem in stems:
            raise BadInputError(f"{item.path} and {stems[stem]} would write the same outputs ({stem}_depth.npy, "
                                f"...) in {out_dir}; rename one or run them separately")
        stems[stem] = item.path
    out = out_dir.resolve()
    inputs_here = {i.path.resolve().name: i.path for i in items if i.path.resolve().parent == out}
    if not inputs_here:
        return
    suffixes = "|".join(re.escape(n[len("x"):]) for n in output_names("x", ply))
    for item in items:
        stem = re.escape(item.path.stem) + (r"_\d{6}" if item.is_video else "")
        pattern = re.compile(f"^{stem}({suffixes})$")
        for name, path in inputs_here.items():
            if pattern.match(name):
                raise BadInputError(f"{path}: is an input and would be overwritten by the outputs of "
                                    f"{item.path} in {out_dir}; choose another --out")


def count_frames(items: Sequence[InputItem]) -> int:
    """Images plus the (estimated) frames of the videos."""
    return sum(VideoReader(i.path).frame_count if i.is_video else 1 for i in items)


def _frames(items: Sequence[InputItem]) -> Iterator[tuple[Path, str, np.ndarray | None]]:
    """(input, output stem, frame) per image or video frame; frame None: an image file still to read."""
    for item in items:
        if item.is_video:
            for i, frame in enumerate(VideoReader(item.path)):
                yield item.path, f"{item.path.stem}_{i:06d}", frame
        else:
            yield item.path, item.path.stem, None


def _write(out_dir: Path, stem: str, result: DepthResult, image: np.ndarray | None, ply: bool,
           ply_stride: int) -> None:
    write_depth_outputs(out_dir, stem, result, to_rgb8(image) if ply else None, ply, ply_stride)


def run_depth_job(items: Sequence[InputItem], out_dir: Path, estimator: DepthEstimator, *,
                  flags: CameraFlags | None = None, ply: bool = False, ply_stride: int = 1,
                  log: Callable[[str], None] = lambda _m: None,
                  wrap: Callable[[Iterable, int], Iterable] | None = None) -> DepthJobSummary:
    """Estimate and write depth for every image and video frame of ``items`` into ``out_dir``.

    ``log`` gets a line the first time each camera source is used (and for images with invalid
    pixels); ``wrap(iterable, total)`` may wrap the frame iterator (a progress bar).
    """
    plan_outputs(items, out_dir, ply)
    summary = DepthJobSummary()
    start = time.perf_counter()
    fallback = estimator.metadata.camera
    total = count_frames(items) if wrap is not None else 0

    def load(key: tuple[Path, str, np.ndarray | None]) -> tuple[Path, str, np.ndarray, np.ndarray]:
        path, stem, frame = key
        image = read_image(path) if frame is None else frame
        return path, stem, image, estimator.network_input(image)

    with sigterm_as_interrupt(), opencv_threads(IO_OPENCV_THREADS), \
            Prefetch(_frames(items), load, label=lambda k: str(k[0])) as prefetch, BackgroundWriter() as writer:
        frames: Iterable = prefetch if wrap is None else wrap(prefetch, total)
        for path, stem, image, x in frames:
            h, w = image.shape[:2]
            camera = resolve_camera(path, w, h, flags, fallback)
            if camera.source not in summary.cameras:
                log(f"camera: {camera.source} (fx={camera.fx:.2f} fy={camera.fy:.2f} cx={camera.cx:.2f} "
                    f"cy={camera.cy:.2f} px at {w}x{h})")
            summary.cameras[camera.source] = summary.cameras.get(camera.source, 0) + 1
            t0 = time.perf_counter()
            result = estimator.result(estimator.run_network(x), w, h, camera)
            summary.model_seconds += time.perf_counter() - t0
            writer.submit(_write, out_dir, stem, result, image if ply else None, ply, ply_stride,
                          label=f"outputs of {path}")
            if result.n_invalid:
                summary.invalid_pixels += result.n_invalid
                summary.images_with_invalid += 1
                log(f"{path}: {result.n_invalid} invalid pixels (non-finite disparity) in {output_names(stem)[0]}")
            summary.images += 1
    summary.seconds = time.perf_counter() - start
    return summary
