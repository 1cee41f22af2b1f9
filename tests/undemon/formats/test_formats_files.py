"""Velodyne .bin, 16-bit depth / disparity PNGs and split lists."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import pytest

from undemon.atomic import is_temp_file
from undemon.errors import BadInputError
from undemon.formats import (
    PACKAGED_SPLITS,
    SplitEntry,
    packaged_split,
    read_depth_png,
    read_disparity_png,
    read_split,
    read_velodyne,
    write_depth_png,
    write_disparity_png,
    write_split,
    write_velodyne,
)


def test_velodyne_round_trip_exact(tmp_path: Path) -> None:
    rng = np.random.default_rng(0)
    pts = rng.normal(scale=20, size=(1000, 4)).astype(np.float32)
    path = tmp_path / "velodyne_points" / "data" / "0000000000.bin"
    write_velodyne(path, pts)
    assert path.stat().st_size == 1000 * 16
    back = read_velodyne(path)
    assert back.dtype == np.float32 and back.shape == (1000, 4)
    np.testing.assert_array_equal(back, pts)
    write_velodyne(tmp_path / "xyz.bin", pts[:, :3])
    np.testing.assert_array_equal(read_velodyne(tmp_path / "xyz.bin")[:, 3], 0)
    assert not any(is_temp_file(p) for p in tmp_path.rglob("*"))


def test_velodyne_errors(tmp_path: Path) -> None:
    bad = tmp_path / "bad.bin"
    bad.write_bytes(b"\0" * 20)
    with pytest.raises(BadInputError, match="multiple of 16"):
        read_velodyne(bad)
    with pytest.raises(BadInputError, match="not found"):
        read_velodyne(tmp_path / "none.bin")
    with pytest.raises(BadInputError, match="shape"):
        write_velodyne(tmp_path / "x.bin", np.zeros((5, 2)))


def test_depth_png_round_trip_and_invalid_values(tmp_path: Path) -> None:
    rng = np.random.default_rng(1)
    depth = rng.uniform(0.5, 200.0, size=(37, 53))
    depth[0, 0], depth[0, 1], depth[0, 2], depth[0, 3], depth[0, 4] = np.nan, np.inf, 0.0, -3.0, 1000.0
    path = tmp_path / "d.png"
    write_depth_png(path, depth)
    raw = cv2.imread(str(path), cv2.IMREAD_UNCHANGED)
    assert raw.dtype == np.uint16 and raw.shape == (37, 53)
    assert raw[0, :4].tolist() == [0, 0, 0, 0] and raw[0, 4] == 65535
    back = read_depth_png(path)
    assert back.dtype == np.float32
    ok = np.ones_like(depth, bool)
    ok[0, :5] = False
    np.testing.assert_allclose(back[ok], depth[ok], atol=0.5 / 256 + 1e-6)
    assert back[0, 4] == pytest.approx(65535 / 256)
    np.testing.assert_array_equal(raw[ok], np.round(depth[ok] * 256))


def test_disparity_png_and_errors(tmp_path: Path) -> None:
    disp = np.full((4, 6), 12.25)
    write_disparity_png(tmp_path / "disp.png", disp)
    np.testing.assert_array_equal(read_disparity_png(tmp_path / "disp.png"), 12.25)
    cv2.imwrite(str(tmp_path / "rgb.png"), np.zeros((4, 4, 3), np.uint8))
    with pytest.raises(BadInputError, match="16-bit single-channel"):
        read_depth_png(tmp_path / "rgb.png")
    (tmp_path / "junk.png").write_bytes(b"not a png")
    with pytest.raises(BadInputError, match="not a readable image"):
        read_depth_png(tmp_path / "junk.png")
    with pytest.raises(BadInputError, match="shape"):
        write_depth_png(tmp_path / "x.png", np.zeros((2, 2, 2)))


def test_read_split_both_formats(tmp_path: Path) -> None:
    path = tmp_path / "split.txt"
    path.write_text("2011_09_26/2011_09_26_drive_0002_sync/image_02/data/0000000069.png\n"
                    "2011_09_26/2011_09_26_drive_0002_sync/image_03/data/0000000070.png\n"
                    "\n"
                    "2011_09_26/2011_09_26_drive_0022_sync 473 r\n"
                    "2011_09_26/2011_09_26_drive_0002_sync 0000000069 l\n"
                    "09 12 l\n"
                    "sequences/09/image_3/000012.png\n")
    entries = read_split(path)
    assert entries == [
        SplitEntry("2011_09_26/2011_09_26_drive_0002_sync", 69, "l"),
        SplitEntry("2011_09_26/2011_09_26_drive_0002_sync", 70, "r"),
        SplitEntry("2011_09_26/2011_09_26_drive_0022_sync", 473, "r"),
        SplitEntry("2011_09_26/2011_09_26_drive_0002_sync", 69, "l"),
        SplitEntry("09", 12, "l"),
        SplitEntry("sequences/09", 12, "r"),
    ]
    assert entries[0].raw_image_path == "2011_09_26/2011_09_26_drive_0002_sync/image_02/data/0000000069.png"
    out = tmp_path / "out.txt"
    write_split(out, entries)
    assert out.read_text().splitlines()[0] == "2011_09_26/2011_09_26_drive_0002_sync 69 l"
    assert read_split(out) == entries


@pytest.mark.parametrize("line, message", [
    ("drive 12 x", "side must be"), ("drive twelve l", "frame is not"), ("a b c d", "4 fields"),
    ("training/image_2/000000_10.png", "not an image path"),
])
def test_read_split_errors(tmp_path: Path, line: str, message: str) -> None:
    path = tmp_path / "s.txt"
    path.write_text("drive 1 l\n" + line + "\n")
    with pytest.raises(BadInputError, match=message) as info:
        read_split(path)
    assert "line 2" in str(info.value) and str(path) in str(info.value)


def test_packaged_splits() -> None:
    assert len(read_split(packaged_split("test_files_eigen"))) == 697
    train = read_split(packaged_split("eigen_zhou/train_files.txt"))
    val = read_split(packaged_split("eigen_zhou/val_files"))
    assert len(train) == 39810 and len(val) == 4424
    assert {e.side for e in train} == {"l", "r"}
    eigen = {e.folder for e in read_split(packaged_split("test_files_eigen"))}
    assert not eigen & {e.folder for e in train}
    for name in PACKAGED_SPLITS:
        assert packaged_split(name).is_file()
    with pytest.raises(BadInputError, match="unknown packaged split"):
        packaged_split("eigen_full/train_files")
