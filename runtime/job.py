"""The job runner: frame source -> estimator -> sinks, with the runtime's pipeline around them.

    source (undemon.runtime.sources) -> estimator (network) -> sinks (undemon.runtime.sinks)

``run_job`` decodes and preprocesses frames ahead on ``workers`` prefetch threads (one for a source
that decodes in order, a video), runs the network on the calling thread, and turns the network's
output into a result and hands it to every sink on one background writer thread
(``undemon.runtime.pipeline``). It resolves each frame's camera from its input's rule, prints the
camera line the first time each camera is used, skips bad input with ``skip_bad``, stops cleanly on
Ctrl-C / SIGTERM (the results computed before it are handed to the sinks, every file written is
complete) and closes every sink once, however the run ends.

Any source and any sinks fit: a new input or output is a class in ``sources`` or ``sinks``, not a
new job. The frames come in the source's order with their timestamps, as a sequence job needs.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, Protocol

import numpy as np

from undemon.camera import Camera
from undemon.errors import BadInputError
from undemon.runtime.intrinsics import camera_log_lines
from undemon.runtime.pipeline import IO_OPENCV_THREADS, BackgroundWriter, Prefetch, opencv_threads, sigterm_as_interrupt
from undemon.runtime.sinks import Sink
from undemon.runtime.sources import CameraRule, Frame, FrameSource

__all__ = ["Estimator", "JobSummary", "run_job"]


class Estimator(Protocol):
    """What the runner runs per frame, in three steps, and once after the last frame
    (``undemon.runtime.estimators``: ``DepthFrames``, ``MotionFrames``)."""

    def network_input(self, image: np.ndarray, *, name: str) -> Any:
        """The network's input of a decoded frame (thread-safe: on the decoding threads);
        BadInputError naming ``name`` for a frame it cannot take."""
        ...

    def run(self, frame: Frame, x: Any, camera: Camera) -> Any:
        """The network's output for ``frame`` (on the calling thread, frame after frame, in order)."""
        ...

    def result(self, raw: Any, width: int, height: int, camera: Camera) -> Any:
        """The result at the frame's ``width`` x ``height`` (on the writer thread): what the sinks take."""
        ...

    def finish(self) -> Any:
        """The results that only the end of the source gives (the last poses of a sequence), or None;
        on the calling thread after the last frame, handed to every sink's ``end``."""
        ...


@dataclass
class JobSummary:
    """Totals of a run."""

    images: int = 0
    seconds: float = 0.0
    model_seconds: float = 0.0
    #: camera source -> frames that used it
    cameras: dict[str, int] = field(default_factory=dict)
    #: (input, problem) of each input skipped as bad input (``skip_bad``)
    skipped: list[tuple[Path, str]] = field(default_factory=list)

    @property
    def mean_ms(self) -> float:
        """Mean wall time per image (read, infer, write) in milliseconds."""
        return 1000.0 * self.seconds / max(self.images, 1)

    @property
    def mean_model_ms(self) -> float:
        """Mean wall time in the network per image in milliseconds (results and writing run beside
        it, on the writer thread)."""
        return 1000.0 * self.model_seconds / max(self.images, 1)


def _loader(estimator: Estimator, skip_bad: bool) -> Callable[[Frame], tuple[Frame, np.ndarray | None]]:
    """On the decoding threads: (the frame with its image, the network input); a frame that cannot
    be read comes back with ``error`` set (``skip_bad``)."""

    def load(frame: Frame) -> tuple[Frame, np.ndarray | None]:
        if frame.error is not None:
            return frame, None
        try:
            image = frame.read()
            return replace(frame, image=image), estimator.network_input(image, name=frame.label)
        except BadInputError as exc:
            if not skip_bad:
                raise
            return replace(frame, error=exc), None

    return load


def _finish(estimator: Estimator, sinks: Sequence[Sink], frame: Frame, raw: np.ndarray, camera: Camera) -> None:
    """On the writer thread: the frame's result at its image's size, to every sink in order."""
    assert frame.image is not None
    h, w = frame.image.shape[:2]
    result = estimator.result(raw, w, h, camera)
    for sink in sinks:
        sink.write(frame, result)


def _end(sinks: Sequence[Sink], tail: Any) -> None:
    """On the writer thread, after every frame's results: the run is complete."""
    for sink in sinks:
        sink.end(tail)


def _close(sinks: Sequence[Sink]) -> None:
    """Close every sink once; the first error is raised after all were closed."""
    error: BaseException | None = None
    for sink in sinks:
        try:
            sink.close()
        except BaseException as exc:  # noqa: BLE001 - raised below, once every sink had its close
            error = error or exc
    if error is not None:
        raise error


class _Run:
    """One run's state on the calling thread: the summary, the log, the skip rule."""

    def __init__(self, summary: JobSummary, skip_bad: bool, log: Callable[[str], None], camera_lines: bool) -> None:
        self.summary, self.skip_bad, self.log, self.camera_lines = summary, skip_bad, log, camera_lines

    def skip(self, frame: Frame, exc: BadInputError) -> None:
        """Record and report a skipped input."""
        self.summary.skipped.append((frame.path, str(exc)))
        self.log(f"skipped: {exc}")

    def camera(self, frame: Frame) -> Camera | None:
        """The frame's camera at its size (None: skipped); the camera line the first time each is used."""
        assert frame.image is not None
        h, w = frame.image.shape[:2]
        try:
            camera = frame.camera.at(w, h)
        except BadInputError as exc:
            if not self.skip_bad or frame.camera.flags_given:  # the flags' fault, not the file's
                raise
            self.skip(frame, exc)
            return None
        cameras = self.summary.cameras
        if camera.source not in cameras and self.camera_lines:
            for line in camera_log_lines(camera):
                self.log(line)
        cameras[camera.source] = cameras.get(camera.source, 0) + 1
        return camera


def run_job(source: FrameSource, estimator: Estimator, sinks: Sequence[Sink], rule: CameraRule, *,
            skip_bad: bool = False, workers: int = 1, log: Callable[[str], None] = lambda _m: None,
            wrap: Callable[[Iterable, int], Iterable] | None = None, summary: JobSummary | None = None,
            camera_lines: bool = True) -> JobSummary:
    """Run ``estimator`` on every frame of ``source`` and hand each result to ``sinks`` in order.

    Args:
        rule: the flags and training camera behind each input's camera.
        skip_bad: skip bad input (an unreadable image or video, a camera that does not fit it):
            logged as ``skipped: <file>: <problem>``, listed in ``summary.skipped``; without it the
            first one raises BadInputError (the results before it are written).
        workers: decoding threads (1 for a source that decodes in order).
        log: gets the camera lines and the skipped inputs; ``wrap(frames, total)`` may wrap the
            frames (a progress bar).
        summary: filled and returned (a ``JobSummary`` subclass with the sinks' own totals, say).
        camera_lines: log each camera the first time it is used (off for a run that takes no
            intrinsics: its calibration files are still checked).

    After the last frame the estimator's ``finish`` result goes to every sink's ``end`` (only when
    the run completes). Raises BadInputError when every input was skipped. Every sink is closed
    once, also after an error or an interrupt (``KeyboardInterrupt``, SIGTERM).
    """
    run = _Run(summary if summary is not None else JobSummary(), skip_bad, log, camera_lines)
    start = time.perf_counter()
    total = source.count(skip_bad) if wrap is not None else 0
    workers = 1 if source.decodes_in_order else workers
    try:
        with sigterm_as_interrupt(), opencv_threads(IO_OPENCV_THREADS), \
                Prefetch(source.frames(rule, skip_bad), _loader(estimator, skip_bad), label=lambda f: str(f.path),
                         workers=workers) as prefetch, BackgroundWriter(finish_on_interrupt=True) as writer:
            for frame, x in (prefetch if wrap is None else wrap(prefetch, total)):
                if frame.error is not None:
                    run.skip(frame, frame.error)
                    continue
                camera = run.camera(frame)
                if camera is None:
                    continue
                t0 = time.perf_counter()
                raw = estimator.run(frame, x, camera)
                run.summary.model_seconds += time.perf_counter() - t0
                writer.submit(_finish, estimator, sinks, frame, raw, camera, label=f"outputs of {frame.path}")
                run.summary.images += 1
            skipped = run.summary.skipped
            if run.summary.images == 0 and skipped:
                raise BadInputError(f"no readable input: all {len(skipped)} skipped (first: {skipped[0][1]})")
            writer.submit(_end, sinks, estimator.finish(), label="the end of the run")
    finally:
        _close(sinks)
    run.summary.seconds = time.perf_counter() - start
    return run.summary
