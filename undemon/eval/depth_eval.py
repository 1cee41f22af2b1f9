"""``evaluate_depth``: a depth split scored with the paper's protocol, as a library call.

    split = open_depth_split(Path("/kitti/raw"), "eigen")
    result = evaluate_depth(split, predictor, DepthProtocol(max_depth=80.0))
    result.mean["abs_rel"], result.per_image[0]

The split (``DepthSplit``: the raw / Eigen split with velodyne or PNG ground truth, the stereo 2015
split, a KITTI object layout, a plain stereo folder) yields one ``DepthSample`` per image; the
predictor (``undemon.eval.predictions``: saved files, or a model) gives each image's depth; the
protocol (``DepthProtocol``) says how they are compared. ``undemon-eval depth`` wraps it.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from undemon.errors import BadInputError
from undemon.eval.depth_data import (
    DepthSample,
    object_samples,
    object_split,
    plain_samples,
    plain_split,
    raw_depth_samples,
    read_depth_split,
    split_image_stems,
    stereo2015_samples,
)
from undemon.eval.depth_metrics import d1_all, evaluate_depth_map, mean_depth_metrics
from undemon.eval.predictions import Predictor

__all__ = ["DepthProtocol", "DepthSplit", "DepthEvaluation", "open_depth_split", "evaluate_depth"]


@dataclass(frozen=True)
class DepthProtocol:
    """How a prediction is scored (depths in metres).

    Attributes:
        min_depth, max_depth: the range scored (the paper: 80 m and 50 m caps).
        crop: "garg", "eigen" or "none" (the stereo 2015 split: every pixel with a disparity).
        median_scaling: scale each prediction by median(gt) / median(pred).
        gt_source: the raw split's ground truth, "velodyne" or "png".
        velodyne_offset: 1 (round(u) - 1, the devkit's) or 0 (plain 0-based pixels).
        baseline: metres for disparity -> depth instead of each frame's (None: the frame's).
    """

    min_depth: float = 1e-3
    max_depth: float = 80.0
    crop: str = "garg"
    median_scaling: bool = False
    gt_source: str = "velodyne"
    velodyne_offset: int = 1
    baseline: float | None = None


@dataclass(frozen=True)
class DepthSplit:
    """A split of images with ground truth: its kind ("eigen"-like raw, "stereo2015", "object",
    "plain"), its entries (split lines) and the data folder."""

    data: Path
    kind: str
    entries: list

    @property
    def stereo(self) -> bool:
        """The stereo 2015 split (disparity ground truth, D1-all)."""
        return self.kind == "stereo2015"

    def image_stems(self) -> list[str]:
        """The name of each split image, in order (what saved predictions are matched by)."""
        return split_image_stems(self.kind, self.entries)

    def samples(self, protocol: DepthProtocol) -> Iterator[DepthSample]:
        """One ``DepthSample`` per entry, in order, read as they are needed."""
        if self.kind == "object":
            return object_samples(self.data, self.entries, protocol.velodyne_offset)
        if self.kind == "plain":
            return plain_samples(self.data, self.entries)
        if self.stereo:
            return stereo2015_samples(self.data, self.entries)
        return raw_depth_samples(self.data, self.entries, protocol.gt_source, protocol.velodyne_offset)

    def truth(self, protocol: DepthProtocol) -> str:
        """What the ground truth is, in words."""
        return {"stereo2015": "stereo 2015 disparity", "object": "velodyne, each frame's calib/",
                "plain": "depth/ PNGs"}.get(self.kind, protocol.gt_source)


def open_depth_split(data: Path, split: str) -> DepthSplit:
    """The split ``split`` (eigen, kitti, object, plain or a split file) over the folder ``data``
    (BadInputError when the folder or the split's files are missing)."""
    if not Path(data).is_dir():
        raise BadInputError(f"{data}: data folder not found")
    if split in ("object", "plain"):
        return DepthSplit(Path(data), split, object_split(data) if split == "object" else plain_split(data))
    kind, entries = read_depth_split(split)
    return DepthSplit(Path(data), kind, entries)


@dataclass(frozen=True)
class DepthEvaluation:
    """The metrics of every image (``per_image``: dicts with "name" and the metric keys) and their
    mean (``mean``: ``undemon.eval.depth_metrics.mean_depth_metrics``, + "d1_all" on stereo 2015)."""

    per_image: list[dict[str, Any]]
    mean: dict[str, Any]

    def median_scales(self) -> list[float]:
        """Each image's median scale (images with ground truth; with ``median_scaling``)."""
        return [m["scale"] for m in self.per_image if m["valid_px"] > 0]


def _score(sample: DepthSample, pred_depth: np.ndarray, pred_disp_px: np.ndarray, stereo: bool,
           p: DepthProtocol) -> dict[str, Any]:
    """One image's metrics."""
    m: dict[str, Any] = {"name": sample.name}
    if stereo:  # monodepth's KITTI split: every pixel with a disparity, ground truth not capped
        m.update(evaluate_depth_map(sample.gt_depth, pred_depth, p.min_depth, p.max_depth, None, p.median_scaling,
                                    mask=sample.gt_disp_px > 0, name=sample.name, cap_gt=False))
        m["d1_all"] = d1_all(sample.gt_disp_px, pred_disp_px)
    else:
        m.update(evaluate_depth_map(sample.gt_depth, pred_depth, p.min_depth, p.max_depth, p.crop,
                                    p.median_scaling, name=sample.name))
    return m


def evaluate_depth(split: DepthSplit, predict: Predictor, protocol: DepthProtocol,
                   wrap: Callable[[Iterable, int], Iterable] | None = None) -> DepthEvaluation:
    """Score ``predict``'s depth of every image of ``split`` (one image at a time: no map is kept,
    697 x 375 x 1242 on KITTI). ``wrap(samples, total)`` may wrap the samples (a progress bar)."""
    samples: Iterable[DepthSample] = split.samples(protocol)
    if wrap is not None:
        samples = wrap(samples, len(split.entries))
    per: list[dict[str, Any]] = []
    for i, s in enumerate(samples):
        if protocol.baseline is not None:
            s.baseline = protocol.baseline
        pred_depth, pred_disp_px = predict(i, s)
        per.append(_score(s, pred_depth, pred_disp_px, split.stereo, protocol))
    mean = mean_depth_metrics(per, protocol.max_depth)
    if split.stereo:
        mean["d1_all"] = float(np.mean([m["d1_all"] for m in per]))
    return DepthEvaluation(per, mean)
