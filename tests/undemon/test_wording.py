"""Counts in messages agree with their number."""

from __future__ import annotations

from undemon.wording import counted


def test_counted() -> None:
    assert counted(1, "frame") == "1 frame" and counted(0, "frame") == "0 frames"
    assert counted(2, "sequence") == "2 sequences" and counted(1.0, "image") == "1 image"
    assert counted(3, "child", "children") == "3 children" and counted(1, "child", "children") == "1 child"
