"""The names of the synthetic drives in KITTI's raw layout: the date folder and each drive's folder."""

from __future__ import annotations

__all__ = ["DATE", "drive_folder"]

#: the date folder of every rendered drive (KITTI raw: DATE/DATE_drive_NNNN_sync)
DATE = "2000_01_01"


def drive_folder(index: int) -> str:
    """Relative raw drive folder of sequence ``index``: ``DATE/DATE_drive_%04d_sync``."""
    return f"{DATE}/{DATE}_drive_{index:04d}_sync"
