"""The runtime reads a plain stereo folder: a drive's left/ frames in natural order, and a folder
of several drives asks for one of them."""

from __future__ import annotations

from pathlib import Path

import pytest

from undemon.errors import BadInputError
from undemon.runtime.inputs import open_sequence


def test_a_plain_drive_is_its_left_frames_and_a_root_of_drives_names_them(tmp_path: Path) -> None:
    for drive in ("d1", "d2"):
        for side in ("left", "right"):
            (tmp_path / drive / side).mkdir(parents=True)
            for name in ("f10.png", "f2.png", ".f0.png"):
                (tmp_path / drive / side / name).write_bytes(b"")
    seq = open_sequence(tmp_path / "d1")
    assert [f.name for f in seq.files] == ["f2.png", "f10.png"] and seq.files[0].parent.name == "left"
    assert seq.root == tmp_path / "d1"  # times.txt and calib.yaml are looked for there
    with pytest.raises(BadInputError, match=r"holds 2 drives \(d1, d2\), no frames of its own: give one drive"):
        open_sequence(tmp_path)
