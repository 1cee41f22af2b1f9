"""Figures of ``undemon-eval pose --plot``: one top-view panel per sequence, side by side.

Each panel is ``undemon.plots.draw_trajectory`` (x right, z forward; metres).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import cv2
import numpy as np

from undemon.atomic import atomic_path
from undemon.errors import OutputError
from undemon.plots import check_plot_name, draw_trajectory

__all__ = ["save_trajectory_panels"]


def save_trajectory_panels(path: Path, panels: Sequence[tuple[str, np.ndarray, np.ndarray]], size: int = 640) -> None:
    """Write one top-view panel per (name, gt [N, 4, 4], pred [N, 4, 4]) camera-to-world poses,
    side by side, to ``path`` (.png / .jpg), atomically.

    Raises:
        OutputError: (exit 3) the file cannot be written there or under that name.
    """
    check_plot_name(path)
    canvas = np.concatenate([draw_trajectory(np.asarray(P)[:, :3, 3], np.asarray(G)[:, :3, 3], size=size,
                                             title=f"sequence {name}") for name, G, P in panels], axis=1)
    with atomic_path(path) as tmp:
        try:
            ok = cv2.imwrite(str(tmp), canvas)
        except cv2.error:
            ok = False
        if not ok:
            raise OutputError(f"{path}: cannot write the plot (use a .png or .jpg name in a writable folder)")
