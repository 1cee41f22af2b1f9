"""runtime/sinks.py: each --save kind's sink writes its file atomically; the record and the count."""

from __future__ import annotations

import json
import os
from pathlib import Path

import cv2
import numpy as np
import pytest

from undemon.camera import Camera
from undemon.errors import OutputError
from undemon.runtime.depth import depth_from_disparity
from undemon.runtime.sinks import (
    ColorSink,
    Depth16Sink,
    InvalidPixels,
    NpySink,
    PlySink,
    RecordedSinks,
    depth_sinks,
    first_output_name,
)
from undemon.runtime.sources import CameraRule, Frame
from undemon.runtime.writers import write_depth_outputs

CAM = Camera(60.0, 60.0, 31.5, 15.5, 64, 32, source="test")


def _result():
    disp = np.linspace(0.01, 0.2, 64 * 32, dtype=np.float32).reshape(32, 64)
    disp[0, :3] = np.nan  # three invalid pixels
    return depth_from_disparity(disp, CAM, 0.5)


def _frame(tmp_path: Path, name: str = "f") -> Frame:
    image = np.random.default_rng(0).integers(0, 255, (32, 64, 3), dtype=np.uint8)
    path = tmp_path / "in" / f"{name}.png"
    path.parent.mkdir(exist_ok=True)
    cv2.imwrite(str(path), image[..., ::-1])
    return Frame(name, path, 0, CameraRule(None, CAM).for_input(None), image=image)


def test_each_kind_writes_the_bytes_of_its_writer(tmp_path: Path) -> None:
    frame, result = _frame(tmp_path), _result()
    sinks = depth_sinks(tmp_path / "out", ("npy", "depth16", "color", "ply"), ply_stride=2)
    assert [type(s) for s in sinks] == [NpySink, Depth16Sink, ColorSink, PlySink]
    for sink in sinks:
        sink.write(frame, result)
        sink.close()
    expected = write_depth_outputs(tmp_path / "ref", "f", result, frame.image, ("npy", "depth16", "color", "ply"), 2)
    assert sorted(p.name for p in (tmp_path / "out").iterdir()) == sorted(p.name for p in expected)
    for ref in expected:
        assert (tmp_path / "out" / ref.name).read_bytes() == ref.read_bytes(), ref.name
    depth = np.load(tmp_path / "out" / "f_depth.npy")
    assert depth.dtype == np.float32 and np.isnan(depth[0, :3]).all() and np.isfinite(depth[1:]).all()
    assert [type(s) for s in depth_sinks(tmp_path, ("color", "npy"))] == [NpySink, ColorSink]  # SAVE_KINDS order


@pytest.mark.parametrize("kind", ["npy", "depth16", "color", "ply"])
def test_a_failing_write_leaves_no_partial_file(tmp_path: Path, monkeypatch: pytest.MonkeyPatch, kind: str) -> None:
    out = tmp_path / "out"
    (sink,) = depth_sinks(out, (kind,))
    frame, result = _frame(tmp_path), _result()
    sink.write(frame, result)
    before = sink.path(frame).read_bytes()

    def no_space(fd: int) -> None:
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(os, "fsync", no_space)  # the bytes are in the temporary file; it never lands
    with pytest.raises((OSError, OutputError)):
        sink.write(frame, _result() if kind != "npy" else depth_from_disparity(np.full((32, 64), 0.1, np.float32),
                                                                                 CAM, 0.5))
    assert [p.name for p in out.iterdir()] == [sink.path(frame).name]  # no temporary file left
    assert sink.path(frame).read_bytes() == before  # the earlier file untouched


def test_recorded_sinks_write_the_record_after_the_files(tmp_path: Path) -> None:
    out = tmp_path / "out"
    order: list[str] = []

    class Spy:
        def write(self, frame: Frame, result: object) -> None:
            order.append("record there" if (out / ".undemon-sources" / f"{frame.name}.json").exists() else "no record")

        def end(self, tail: object) -> None:
            order.append("ended")

        def close(self) -> None:
            order.append("closed")

    recorded = RecordedSinks(out, [NpySink(out), Spy()])
    frame = _frame(tmp_path)
    recorded.write(frame, _result())
    record = json.loads((out / ".undemon-sources" / "f.json").read_text())
    assert str(frame.path) in json.dumps(record)
    recorded.write(frame, _result())  # the old record is gone while the files are rewritten
    recorded.end(None)
    recorded.close()
    assert order == ["no record", "no record", "ended", "closed"]


def test_invalid_pixels_are_counted_and_named_by_the_first_output(tmp_path: Path) -> None:
    lines: list[str] = []
    count = InvalidPixels(lines.append, first_output_name(("depth16", "color")))
    frame = _frame(tmp_path)
    count.write(frame, _result())
    count.write(frame, depth_from_disparity(np.full((32, 64), 0.1, np.float32), CAM, 0.5))
    assert (count.pixels, count.frames) == (3, 1)
    assert lines == [f"{frame.path}: 3 invalid pixels (non-finite disparity) in f_depth.png"]
