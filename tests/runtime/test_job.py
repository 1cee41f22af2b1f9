"""runtime/job.py: source -> estimator -> sinks; one write per frame in order, end() once when the
run completed (with the estimator's finish()), close() once."""

from __future__ import annotations

import threading
from pathlib import Path

import cv2
import numpy as np
import pytest

from undemon.camera import Camera
from undemon.errors import BadInputError, OutputError
from undemon.runtime.job import JobSummary, run_job
from undemon.runtime.sources import CameraRule, Frame, Inputs

TRAINING = Camera(180.0, 180.0, 127.5, 63.5, 256, 128, source="model training camera")
RULE = CameraRule(None, TRAINING)


class FakeEstimator:
    """Mean grey level as the 'network'; the result names the frame's size and camera."""

    def __init__(self, stop_at: int | None = None) -> None:
        self.stop_at, self.runs = stop_at, 0
        self.threads: set[str] = set()

    def network_input(self, image: np.ndarray, *, name: str) -> np.ndarray:
        return np.asarray(image, np.float32).mean(keepdims=True)

    def run(self, frame: Frame, x: np.ndarray, camera: Camera) -> np.ndarray:
        if self.runs == self.stop_at:
            raise KeyboardInterrupt  # Ctrl-C while the network runs
        self.runs += 1
        return x

    def result(self, raw: np.ndarray, width: int, height: int, camera: Camera) -> tuple:
        self.threads.add(threading.current_thread().name)
        return float(raw.ravel()[0]), width, height, camera.fx

    def finish(self) -> str:
        return f"after {self.runs} frames"


class Recorder:
    """A sink that records its calls."""

    def __init__(self) -> None:
        self.calls: list[tuple[str, object]] = []

    def write(self, frame: Frame, result: object) -> None:
        self.calls.append(("write", frame.name))

    def end(self, tail: object) -> None:
        self.calls.append(("end", tail))

    def close(self) -> None:
        self.calls.append(("close", None))


def _folder(tmp_path: Path, n: int = 5) -> Path:
    folder = tmp_path / "frames"
    folder.mkdir()
    for i in range(n):
        cv2.imwrite(str(folder / f"{i}.png"), np.full((64, 128, 3), 10 * i, np.uint8))
    return folder


def test_one_write_per_frame_in_order_and_close_once(tmp_path: Path) -> None:
    sink, lines = Recorder(), []
    summary = run_job(Inputs([str(_folder(tmp_path, 5))]), FakeEstimator(), [sink], RULE, workers=2, log=lines.append)
    assert sink.calls == [("write", str(i)) for i in range(5)] + [("end", "after 5 frames"), ("close", None)]
    assert summary.images == 5 and summary.cameras == {lines[0].split(" (fx=")[0][len("camera: "):]: 5}
    assert lines[0].startswith("camera: model training camera scaled to 128x64")


def test_an_interrupt_closes_every_sink_once_after_the_frames_before_it(tmp_path: Path) -> None:
    first, second = Recorder(), Recorder()
    with pytest.raises(KeyboardInterrupt):
        run_job(Inputs([str(_folder(tmp_path, 6))]), FakeEstimator(stop_at=3), [first, second], RULE)
    for sink in (first, second):
        writes = [name for kind, name in sink.calls if kind == "write"]
        assert writes == [str(i) for i in range(len(writes))] and len(writes) <= 3  # in order, none after it
        assert sink.calls[-1] == ("close", None) and sink.calls.count(("close", None)) == 1
        assert not [c for c in sink.calls if c[0] == "end"]  # no end: the run did not complete


def test_a_sink_that_fails_stops_the_run_and_still_every_sink_is_closed(tmp_path: Path) -> None:
    class Full(Recorder):
        def write(self, frame: Frame, result: object) -> None:
            super().write(frame, result)
            if frame.name == "1":
                raise OSError(28, "No space left on device")

    full, after = Full(), Recorder()
    with pytest.raises(OutputError, match=r"outputs of .*1\.png: .*No space left on device"):
        run_job(Inputs([str(_folder(tmp_path, 4))]), FakeEstimator(), [full, after], RULE)
    assert after.calls[:1] == [("write", "0")] and ("write", "1") not in after.calls
    assert full.calls[-1] == after.calls[-1] == ("close", None)
    assert not [c for c in full.calls + after.calls if c[0] == "end"]


def test_a_new_sink_is_one_class_the_runner_takes_as_it_is(tmp_path: Path) -> None:
    class MeanGrey:
        """Collects each frame's result and where it ran; no change to the runner."""

        def __init__(self) -> None:
            self.means: dict[str, float] = {}
            self.closed = 0

        def write(self, frame: Frame, result: tuple) -> None:
            self.means[frame.name] = result[0]

        def end(self, tail: object) -> None:
            self.tail = tail

        def close(self) -> None:
            self.closed += 1

    sink, estimator = MeanGrey(), FakeEstimator()
    run_job(Inputs([str(_folder(tmp_path, 3))]), estimator, [sink], RULE)
    assert sink.means == {"0": 0.0, "1": 10.0, "2": 20.0} and sink.closed == 1 and sink.tail == "after 3 frames"
    assert estimator.threads == {"undemon-writer"}  # results are made on the writer thread


def test_skip_bad_skips_and_reports_and_all_bad_is_an_error(tmp_path: Path) -> None:
    folder = _folder(tmp_path, 3)
    (folder / "1.png").write_bytes(b"")
    sink, lines = Recorder(), []
    summary = run_job(Inputs([str(folder)]), FakeEstimator(), [sink], RULE, skip_bad=True, log=lines.append)
    assert [n for k, n in sink.calls if k == "write"] == ["0", "2"] and summary.images == 2
    assert [str(p.name) for p, _ in summary.skipped] == ["1.png"] and any(m.startswith("skipped: ") for m in lines)
    with pytest.raises(BadInputError, match="image file is empty"):
        run_job(Inputs([str(folder)]), FakeEstimator(), [Recorder()], RULE)
    (folder / "0.png").write_bytes(b"")
    (folder / "2.png").write_bytes(b"x")
    bad = Recorder()
    with pytest.raises(BadInputError, match="no readable input: all 3 skipped"):
        run_job(Inputs([str(folder)]), FakeEstimator(), [bad], RULE, skip_bad=True)
    assert bad.calls == [("close", None)]


def test_the_summary_given_is_filled(tmp_path: Path) -> None:
    class Mine(JobSummary):
        extra = 7

    summary = Mine()
    assert run_job(Inputs([str(_folder(tmp_path, 2))]), FakeEstimator(), [], RULE, summary=summary) is summary
    assert summary.images == 2 and summary.seconds > 0
