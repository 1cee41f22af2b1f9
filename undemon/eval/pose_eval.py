"""``evaluate_poses``: trajectories scored against their ground truth, as a library call.

    result = evaluate_poses([PoseSequence("09", gt, pred)], snippet=3)
    result.per_sequence["09"]["ate_snippet_m"], result.mean()["t_err_pct"]

Each ``PoseSequence`` holds camera-to-world poses [N, 4, 4] (metres) of the ground truth and the
prediction over the same frames, and optionally the pose network's own prediction per window
(SfMLearner's snippet ATE). The metrics are ``undemon.eval.pose_metrics.evaluate_trajectory``'s.
``undemon-eval pose`` wraps it.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from undemon.errors import BadInputError
from undemon.eval.pose_metrics import MOTION_KEYS, POSE_METRIC_KEYS, SFM_SNIPPET_KEYS, evaluate_trajectory
from undemon.eval.tables import mean_over_sequences

__all__ = ["PoseSequence", "PoseEvaluation", "evaluate_poses"]


@dataclass(frozen=True)
class PoseSequence:
    """One sequence: its name, ground truth and prediction [N, 4, 4] (camera-to-world, metres),
    where each came from (for messages and the report) and the network's windows [N-n+1, n, 4, 4]
    relative to each window's first frame (None: no SfMLearner-form snippet ATE)."""

    name: str
    gt: np.ndarray
    pred: np.ndarray
    gt_source: str = "ground truth"
    pred_source: str = "prediction"
    windows: np.ndarray | None = None


@dataclass(frozen=True)
class PoseEvaluation:
    """The metrics of each sequence (``per_sequence``: name -> the metric keys, "notes", "gt",
    "pred"), in order."""

    per_sequence: dict[str, dict[str, Any]]
    snippet: int
    scale_align: bool

    @property
    def has_sfm_windows(self) -> bool:
        """Whether any sequence has the SfMLearner-form snippet ATE."""
        return any(SFM_SNIPPET_KEYS[0] in m for m in self.per_sequence.values())

    def mean(self) -> dict[str, Any]:
        """The mean over the sequences of every metric key."""
        keys = POSE_METRIC_KEYS + MOTION_KEYS + (SFM_SNIPPET_KEYS if self.has_sfm_windows else ())
        return dict(mean_over_sequences(self.per_sequence, keys))

    def report(self) -> dict[str, Any]:
        """The JSON report: the means at the top level, each sequence under "sequences"."""
        payload = self.mean()
        payload.update({"snippet": self.snippet, "scale_align": self.scale_align, "sequences": self.per_sequence})
        return payload


def evaluate_poses(sequences: Sequence[PoseSequence], snippet: int = 3, scale_align: bool = False) -> PoseEvaluation:
    """Score every sequence: ``snippet``-frame windows of the chained trajectory, full-trajectory
    ATE, RPE, the KITTI devkit errors (paths over 100 m); ``scale_align`` fits a scale per snippet.

    Raises BadInputError when a prediction lists another number of frames than its ground truth,
    or a sequence is shorter than ``snippet``.
    """
    per: dict[str, dict[str, Any]] = {}
    for seq in sequences:
        n_gt, n_pred = seq.gt.shape[0], seq.pred.shape[0]
        if n_pred != n_gt:
            raise BadInputError(f"{seq.pred_source}: {n_pred} poses, but {seq.gt_source} has {n_gt}")
        if n_gt < snippet:
            raise BadInputError(f"{seq.gt_source}: {n_gt} poses, fewer than --snippet {snippet}")
        m = evaluate_trajectory(seq.gt, seq.pred, snippet=snippet, scale_align=scale_align, windows=seq.windows)
        m["gt"], m["pred"] = seq.gt_source, seq.pred_source
        per[seq.name] = m
    return PoseEvaluation(per, snippet, scale_align)
