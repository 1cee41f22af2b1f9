"""The record of each prediction's image (``undemon.formats.prediction_source``): the same bytes match
wherever the data set lies; other bytes, a changed file or a video's frame are refused naming the
prediction; a broken record is refused naming itself."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from undemon.errors import BadInputError
from undemon.formats.prediction_source import (
    SOURCES_DIR,
    check_source,
    forget_source,
    missing_records_note,
    read_source,
    record_path,
    write_source,
)


def _image(path: Path, data: bytes) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_bytes(data)
    return path


def test_the_same_bytes_match_anywhere_and_other_bytes_are_refused(tmp_path: Path) -> None:
    image = _image(tmp_path / "a" / "0000000000.png", b"frame of drive a")
    out = tmp_path / "out"
    write_source(out, "0000000000", image)
    record = read_source(out, "0000000000")
    assert record is not None and record["image"] == str(image.resolve())
    assert record_path(out, "0000000000").parent == out / SOURCES_DIR
    moved = tmp_path / "moved" / "0000000000.png"
    moved.parent.mkdir()
    shutil.copy(image, moved)
    check_source(out / "0000000000_depth.npy", record, moved)  # the data set moved: still the same image
    other = _image(tmp_path / "b" / "0000000000.png", b"frame of drive b")
    with pytest.raises(BadInputError, match=f"^{out / '0000000000_depth.npy'}: predicted from {image.resolve()}, "
                                            f"not from the split's image {other} "):
        check_source(out / "0000000000_depth.npy", record, other)
    image.write_bytes(b"the file was replaced since")
    with pytest.raises(BadInputError, match="before its bytes changed"):
        check_source(out / "0000000000_depth.npy", record, image)


def test_a_video_frame_is_no_split_image(tmp_path: Path) -> None:
    video = _image(tmp_path / "drive.mp4", b"not read: a frame has no file of its own")
    write_source(tmp_path / "out", "drive_000003", video, video_frame=True)
    record = read_source(tmp_path / "out", "drive_000003")
    assert record == {"image": str(video.resolve()), "sha256": None}
    split_image = _image(tmp_path / "x.png", b"x")
    with pytest.raises(BadInputError, match="predicted from a frame of the video"):
        check_source(tmp_path / "out" / "drive_000003_depth.npy", record, split_image)


def test_missing_and_broken_records(tmp_path: Path) -> None:
    image = _image(tmp_path / "i.png", b"i")
    write_source(tmp_path, "i", image)
    assert missing_records_note(tmp_path, ["i"]) is None
    assert missing_records_note(tmp_path, ["i", "j"]) == (
        f"note: {tmp_path}: 1 of 2 predictions carry no record of the image they were predicted from (written by "
        "an older undemon-infer depth): matched by file name only")
    forget_source(tmp_path, "i")
    assert read_source(tmp_path, "i") is None
    record_path(tmp_path, "k").write_text("{not json")
    with pytest.raises(BadInputError, match=f"^{record_path(tmp_path, 'k')}: unreadable record"):
        read_source(tmp_path, "k")
    record_path(tmp_path, "k").write_text("[1, 2]")
    with pytest.raises(BadInputError, match="not a record of the predicted image"):
        read_source(tmp_path, "k")
