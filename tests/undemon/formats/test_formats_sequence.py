"""undemon.formats.sequence: which files are frames, their order, times.txt; and the one TUM line format."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from undemon.errors import BadInputError
from undemon.formats import format_tum_line, read_tum, write_tum
from undemon.formats.sequence import frame_folder, list_folder_images, natural_key, read_times


def test_natural_order_and_no_hidden_files(tmp_path: Path) -> None:
    for name in ["f10.png", "f2.png", "f1.png", ".f0.png", "F3.JPG", "notes.txt", "f12.png"]:
        (tmp_path / name).write_bytes(b"")
    (tmp_path / "f11.png").mkdir()  # a folder is no frame
    assert [p.name for p in list_folder_images(tmp_path)] == ["f1.png", "f2.png", "F3.JPG", "f10.png", "f12.png"]
    assert sorted(["a10", "a9", "a100"], key=natural_key) == ["a9", "a10", "a100"]


def test_frame_folder_follows_the_kitti_layouts(tmp_path: Path) -> None:
    (tmp_path / "seq" / "image_2").mkdir(parents=True)
    (tmp_path / "drive" / "image_02" / "data").mkdir(parents=True)
    (tmp_path / "plain").mkdir()
    assert frame_folder(tmp_path / "seq") == tmp_path / "seq" / "image_2"
    assert frame_folder(tmp_path / "drive") == tmp_path / "drive" / "image_02" / "data"
    assert frame_folder(tmp_path / "plain") == tmp_path / "plain"


def test_the_runtime_lists_sequences_with_it(tmp_path: Path) -> None:
    from undemon.runtime.inputs import open_sequence

    (tmp_path / "image_2").mkdir()
    for name in ["10.png", "9.png", ".9.png"]:
        (tmp_path / "image_2" / name).write_bytes(b"")
    assert [p.name for p in open_sequence(tmp_path).files] == ["9.png", "10.png"]


def test_read_times(tmp_path: Path) -> None:
    path = tmp_path / "times.txt"
    path.write_text("0.000000e+00\n\n1.036e-01 extra\n")
    np.testing.assert_allclose(read_times(path), [0.0, 0.1036])
    path.write_text("0\nabc\n")
    with pytest.raises(BadInputError, match="line 2: not a timestamp"):
        read_times(path)
    path.write_text("0\nnan\n")
    with pytest.raises(BadInputError, match="non-finite"):
        read_times(path)


def test_one_tum_line_format_for_the_file_writer_and_the_incremental_log(tmp_path: Path) -> None:
    from undemon.runtime.pose_log import PoseLog

    rng = np.random.default_rng(0)
    poses = np.tile(np.eye(4), (3, 1, 1))
    q = rng.normal(size=(3, 4))
    from undemon.formats import quaternion_to_rotation

    poses[:, :3, :3] = quaternion_to_rotation(q)
    poses[:, :3, 3] = rng.normal(size=(3, 3))
    stamps = np.array([0.0, 0.1036, 0.2072])
    write_tum(tmp_path / "a.txt", stamps, poses)
    with PoseLog(tmp_path / "k.txt", tmp_path / "b.txt") as log:
        for t, p in zip(stamps, poses):
            log.append(p, float(t))
    assert (tmp_path / "a.txt").read_text() == (tmp_path / "b.txt").read_text()
    first = (tmp_path / "a.txt").read_text().splitlines()[0]
    assert first == format_tum_line(0.0, poses[0]) and len(first.split()) == 8
    t, back = read_tum(tmp_path / "b.txt")
    np.testing.assert_allclose(back, poses, atol=1e-8)
