"""Atomic writes: complete files only, nothing left behind on failure, normal permissions."""

from __future__ import annotations

import os
import stat
from pathlib import Path

import pytest

from undemon.atomic import atomic_open, atomic_write_text, is_temp_file


def test_write_replaces_only_when_complete(tmp_path: Path) -> None:
    target = tmp_path / "out.txt"
    atomic_write_text(target, "old")
    with pytest.raises(RuntimeError):
        with atomic_open(target, "w") as handle:
            handle.write("half of the new")
            raise RuntimeError("crash mid-write")
    assert target.read_text() == "old"
    assert not [p for p in tmp_path.iterdir() if is_temp_file(p)]


def test_output_permissions_follow_the_umask(tmp_path: Path) -> None:
    umask = os.umask(0)
    os.umask(umask)
    target = tmp_path / "depth.txt"
    atomic_write_text(target, "x")
    assert stat.S_IMODE(target.stat().st_mode) == 0o666 & ~umask


def test_remove_temp_files_takes_only_unfinished_writes(tmp_path: Path) -> None:
    from undemon.atomic import atomic_path, is_temp_file, remove_temp_files

    done = tmp_path / "done.npy"
    with atomic_path(done) as tmp:
        Path(tmp).write_bytes(b"complete")
        left = tmp_path / Path(tmp).name  # what a process killed here would leave
        left.with_name(left.name + "-copy").write_bytes(b"half")
    (tmp_path / "keep.json").write_text("{}")
    assert remove_temp_files(tmp_path) == 1
    assert sorted(p.name for p in tmp_path.iterdir()) == ["done.npy", "keep.json"]
    assert not [p for p in tmp_path.iterdir() if is_temp_file(p)]
