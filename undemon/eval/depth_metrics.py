"""Depth metrics of the KITTI protocols (Eigen et al.; monodepth's evaluation code).

All depths are in metres, 0 (or non-finite) = no ground truth. Per-image metrics are
computed on the valid, cropped pixels and then averaged over images (as monodepth does).
"""

from __future__ import annotations

from collections.abc import Sequence

import cv2
import numpy as np

from undemon.disparity import invalid_mask
from undemon.errors import BadInputError

__all__ = ["DEPTH_METRIC_KEYS", "compute_depth_metrics", "garg_crop_mask", "eigen_crop_mask",
           "crop_mask", "evaluate_depth_map", "mean_depth_metrics", "evaluate_depth_maps", "d1_all"]

#: The metric names in the paper's column order (errors, then accuracies).
DEPTH_METRIC_KEYS: tuple[str, ...] = ("abs_rel", "sq_rel", "rmse", "rmse_log", "d1", "d2", "d3")


def compute_depth_metrics(gt: np.ndarray, pred: np.ndarray) -> dict[str, float]:
    """Metrics of 1-D arrays of valid depths (metres, > 0), ``gt`` and ``pred`` the same shape.

    abs_rel = mean(|gt - pred| / gt), sq_rel = mean((gt - pred)^2 / gt), rmse (metres),
    rmse_log (natural log), d_k = fraction with max(gt/pred, pred/gt) < 1.25^k.
    """
    gt = np.asarray(gt, dtype=np.float64).ravel()
    pred = np.asarray(pred, dtype=np.float64).ravel()
    if gt.shape != pred.shape:
        raise BadInputError(f"depth metrics: gt has {gt.size} values, pred has {pred.size}")
    if gt.size == 0:
        raise BadInputError("depth metrics: no valid ground-truth pixels")
    if np.any(gt <= 0) or np.any(pred <= 0):
        raise BadInputError("depth metrics: depths must be > 0 (mask invalid pixels first)")
    thresh = np.maximum(gt / pred, pred / gt)
    diff = gt - pred
    return {
        "abs_rel": float(np.mean(np.abs(diff) / gt)),
        "sq_rel": float(np.mean(diff ** 2 / gt)),
        "rmse": float(np.sqrt(np.mean(diff ** 2))),
        "rmse_log": float(np.sqrt(np.mean((np.log(gt) - np.log(pred)) ** 2))),
        "d1": float(np.mean(thresh < 1.25)),
        "d2": float(np.mean(thresh < 1.25 ** 2)),
        "d3": float(np.mean(thresh < 1.25 ** 3)),
    }


def _box_mask(h: int, w: int, rows: tuple[float, float], cols: tuple[float, float]) -> np.ndarray:
    box = np.array([rows[0] * h, rows[1] * h, cols[0] * w, cols[1] * w]).astype(np.int32)
    mask = np.zeros((h, w), dtype=bool)
    mask[box[0]:box[1], box[2]:box[3]] = True
    return mask


def garg_crop_mask(h: int, w: int) -> np.ndarray:
    """[h, w] bool: Garg et al.'s crop, rows 0.40810811 h .. 0.99189189 h, cols 0.03594771 w .. 0.96405229 w.

    Bounds are truncated to int as in monodepth (``astype(np.int32)``), end exclusive.
    """
    return _box_mask(h, w, (0.40810811, 0.99189189), (0.03594771, 0.96405229))


def eigen_crop_mask(h: int, w: int) -> np.ndarray:
    """[h, w] bool: Eigen et al.'s crop, rows 0.3324324 h .. 0.91351351 h, cols 0.0359477 w .. 0.96405229 w."""
    return _box_mask(h, w, (0.3324324, 0.91351351), (0.0359477, 0.96405229))


def crop_mask(h: int, w: int, crop: str | None) -> np.ndarray:
    """The mask of ``crop`` = "garg", "eigen" or None / "none" (all pixels)."""
    if crop is None or crop == "none":
        return np.ones((h, w), dtype=bool)
    if crop == "garg":
        return garg_crop_mask(h, w)
    if crop == "eigen":
        return eigen_crop_mask(h, w)
    raise BadInputError(f"unknown crop {crop!r}: use garg, eigen or none")


def _resize_to(pred: np.ndarray, h: int, w: int) -> np.ndarray:
    if pred.shape == (h, w):
        return pred
    return cv2.resize(pred, (w, h), interpolation=cv2.INTER_LINEAR)


def evaluate_depth_map(gt: np.ndarray, pred: np.ndarray, min_depth: float = 1e-3, max_depth: float = 80.0,
                       crop: str | None = "garg", median_scaling: bool = False, mask: np.ndarray | None = None,
                       name: str = "image", cap_gt: bool = True) -> dict[str, float]:
    """Metrics of one predicted depth map against its ground truth (see :func:`evaluate_depth_maps`).

    gt: [H, W] metres (0 / non-finite = none); pred: [h, w] metres, resized (bilinear) to H x W.
    ``cap_gt=False`` keeps ground truth beyond the depth range (only gt > 0 and ``mask``), as
    monodepth does on the KITTI split; predictions are clipped to the range either way. A
    prediction pixel without depth (NaN as ``undemon-infer`` writes it, inf, or <= 0) counts
    as ``max_depth`` (as a zero disparity would), so invalid pixels are never dropped.
    Returns the metrics plus ``scale``, ``valid_px`` and ``invalid_pred_px`` (how many of the
    evaluated pixels had no predicted depth); NaN metrics when no pixel is valid.
    """
    gt = np.asarray(gt, dtype=np.float64)
    pred = np.asarray(pred, dtype=np.float32)
    if gt.ndim != 2 or pred.ndim != 2:
        raise BadInputError(f"depth evaluation: {name}: expected 2-D maps, got gt {gt.shape}, pred {pred.shape}")
    h, w = gt.shape
    pred = _resize_to(pred, h, w).astype(np.float64)
    with np.errstate(invalid="ignore"):
        valid = np.isfinite(gt) & ((gt > min_depth) & (gt < max_depth) if cap_gt else gt > 0) & crop_mask(h, w, crop)
    if mask is not None:
        extra = np.asarray(mask, dtype=bool)
        if extra.shape != (h, w):
            raise BadInputError(f"depth evaluation: {name}: mask {extra.shape} vs gt {(h, w)}")
        valid &= extra
    if not valid.any():
        return {**{k: float("nan") for k in DEPTH_METRIC_KEYS}, "scale": float("nan"), "valid_px": 0.0,
                "invalid_pred_px": 0.0}
    g = gt[valid]
    p = pred[valid]
    invalid = invalid_mask(p)  # no depth there: NaN (the package's convention), inf or <= 0
    scale = 1.0
    if median_scaling:
        med = float(np.median(p[~invalid])) if (~invalid).any() else 0.0
        if med <= 0:
            raise BadInputError(f"depth evaluation: {name}: median prediction is {med}")
        scale = float(np.median(g)) / med
        p = p * scale
    p = np.clip(np.where(invalid, max_depth, p), min_depth, max_depth)  # invalid: as far as counted, never dropped
    m = compute_depth_metrics(g, p)
    m["scale"] = scale
    m["valid_px"] = float(g.size)
    m["invalid_pred_px"] = float(np.count_nonzero(invalid))
    return m


def mean_depth_metrics(per_image: Sequence[dict[str, float]], max_depth: float = 80.0) -> dict[str, float]:
    """Means over the images that had valid pixels, plus ``num_images`` (their count)."""
    used = [m for m in per_image if m["valid_px"] > 0]
    if not used:
        raise BadInputError(f"depth evaluation: none of the {len(per_image)} images has a valid "
                            f"ground-truth pixel below {max_depth} m")
    mean = {k: float(np.mean([m[k] for m in used])) for k in (*DEPTH_METRIC_KEYS, "scale")}
    mean["num_images"] = float(len(used))
    return mean


def evaluate_depth_maps(gt_list: Sequence[np.ndarray], pred_list: Sequence[np.ndarray],
                        min_depth: float = 1e-3, max_depth: float = 80.0, crop: str | None = "garg",
                        median_scaling: bool = False,
                        masks: Sequence[np.ndarray | None] | None = None,
                        ) -> tuple[dict[str, float], list[dict[str, float]]]:
    """Mean and per-image metrics of predicted depth maps against ground-truth depth maps.

    gt_list: [H_i, W_i] depths in metres (0 / non-finite = none). pred_list: [h_i, w_i] depths
    in metres, resized (bilinear) to the ground truth's size if needed. Valid pixels:
    min_depth < gt < max_depth inside ``crop`` (and inside ``masks[i]`` where given; the KITTI
    split passes ``gt_disp > 0`` here with ``crop=None``). With ``median_scaling`` pred is
    multiplied by median(gt) / median(pred) over the valid pixels; then pred is clipped to
    [min_depth, max_depth] (monodepth's order; a pixel without predicted depth, NaN, inf or
    <= 0, counts as max_depth, see :func:`evaluate_depth_map`). Per-image dicts also hold ``scale`` (1.0 without
    median scaling) and ``valid_px``;
    an image without a valid pixel gets NaN metrics and is left out of the mean. The mean dict
    holds the means of the metrics and of ``scale`` and ``num_images`` (the images that had
    valid pixels).
    """
    if len(gt_list) != len(pred_list):
        raise BadInputError(f"depth evaluation: {len(gt_list)} ground-truth maps but {len(pred_list)} predictions")
    if len(gt_list) == 0:
        raise BadInputError("depth evaluation: no images")
    if masks is not None and len(masks) != len(gt_list):
        raise BadInputError(f"depth evaluation: {len(masks)} masks for {len(gt_list)} images")
    per_image = [evaluate_depth_map(gt, pred, min_depth, max_depth, crop, median_scaling,
                                    None if masks is None else masks[i], name=f"image {i}")
                 for i, (gt, pred) in enumerate(zip(gt_list, pred_list))]
    return mean_depth_metrics(per_image, max_depth), per_image


def d1_all(gt_disp_px: np.ndarray, pred_disp_px: np.ndarray) -> float:
    """KITTI 2015 D1-all in percent: bad pixels have |dd| >= 3 px and |dd| / d_gt >= 5 %.

    gt_disp_px: [H, W] ground-truth disparity in pixels (<= 0 = none); pred_disp_px: [H, W]
    predicted disparity in pixels at the same resolution. A ground-truth pixel whose predicted
    disparity is invalid (NaN as a ``_depth.npy`` converts back, inf, or <= 0) is bad, so saved
    depth maps and a model's disparities count the same pixels.
    """
    gt = np.asarray(gt_disp_px, dtype=np.float64)
    pred = np.asarray(pred_disp_px, dtype=np.float64)
    if gt.shape != pred.shape:
        raise BadInputError(f"D1-all: gt disparity {gt.shape} vs prediction {pred.shape}")
    mask = np.isfinite(gt) & (gt > 0)
    if not mask.any():
        raise BadInputError("D1-all: no valid ground-truth disparity")
    p = pred[mask]
    invalid = invalid_mask(p)
    with np.errstate(invalid="ignore"):
        dd = np.abs(gt[mask] - p)
        bad = invalid | ((dd >= 3.0) & (dd / gt[mask] >= 0.05))
    return float(100.0 * bad.sum() / mask.sum())
