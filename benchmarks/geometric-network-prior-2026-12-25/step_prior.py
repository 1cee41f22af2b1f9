"""The pose network's steps as a prior on the length of the geometric odometry's steps (the probe's, not the runtime's).

The geometric step takes its length (metres) from the depth network's depth at one frame, so a
frame whose depth is read wrong gives one step of the wrong length while its direction and turn
stay right. The pose network's steps follow the speed profile from the images alone, though at a
scale of their own. ``StepLengthPrior`` keeps the recent ratios of the two lengths; a geometric
step whose length leaves the pose network's step times their median ratio by more than
``max_ratio`` (either way) is given that expected length, its direction and rotation kept. Steps
shorter than ``min_length_m`` (a standstill, a crawl) are not judged.
"""

from __future__ import annotations

from collections import deque

import numpy as np

__all__ = ["StepLengthPrior"]


class StepLengthPrior:
    """Judge geometric steps against the pose network's; ``check`` returns the step to use."""

    def __init__(self, max_ratio: float, window: int = 10, min_history: int = 5, min_length_m: float = 0.1) -> None:
        if max_ratio <= 1.0:
            raise ValueError(f"max_ratio must be above 1, got {max_ratio}")
        self.log_max = float(np.log(max_ratio))
        self.history: deque[float] = deque(maxlen=window)  # log(geometric length / network length), accepted steps
        self.min_history = min_history
        self.min_length_m = min_length_m

    def check(self, geometric: np.ndarray, network: np.ndarray) -> tuple[np.ndarray, bool]:
        """(the step T_{t->t+1} [4, 4] to use, whether its length was replaced) for the geometric step
        ``geometric`` and the pose network's ``network`` of the same two frames."""
        length, length_net = float(np.linalg.norm(geometric[:3, 3])), float(np.linalg.norm(network[:3, 3]))
        if length < self.min_length_m or length_net <= 1e-9 or not np.isfinite(length_net):
            return geometric, False
        ratio = float(np.log(length / length_net))
        if len(self.history) >= self.min_history:
            expected = float(np.median(self.history))
            if abs(ratio - expected) > self.log_max:
                held = geometric.copy()
                held[:3, 3] *= np.exp(expected) * length_net / length
                return held, True
        self.history.append(ratio)
        return geometric, False
