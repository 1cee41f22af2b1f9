"""The pose network's own prediction for every window, kept while the odometry runs (torch-free).

``WindowRecorder`` wraps any pose source (``undemon.runtime.odometry.PoseSource``: ``snippet``,
``target_index``, ``prepare``, ``relative_poses``) and keeps each window's T_{target->source};
``windows()`` gives them relative to each window's first frame for SfMLearner's snippet ATE
(``undemon.eval.pose_metrics.snippet_ate_windows``). ``Odometry`` asks for every window in
order (start frames 0, 1, ..., N - n), so window k covers frames k..k+n-1.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from undemon.eval.pose_metrics import windows_from_relative

__all__ = ["WindowRecorder"]


class WindowRecorder:
    """A pose source that records the relative poses of the source it wraps (memory: 16 floats a pose)."""

    def __init__(self, source: Any) -> None:
        self.source = source
        self.snippet = int(source.snippet)
        self.target_index = int(source.target_index)
        self._relative: list[np.ndarray] = []

    def prepare(self, frame: Any) -> Any:
        return self.source.prepare(frame)

    def relative_poses(self, window: Sequence[Any]) -> np.ndarray:
        rel = np.asarray(self.source.relative_poses(window), dtype=np.float64)
        self._relative.append(rel.copy())
        return rel

    def windows(self) -> np.ndarray:
        """[S, n, 4, 4] poses of each recorded window relative to its first frame."""
        if not self._relative:
            return np.zeros((0, self.snippet, 4, 4))
        return windows_from_relative(np.stack(self._relative), self.target_index)
