"""Top-view (x-z) trajectory figure drawn with OpenCV (no matplotlib).

Camera frame convention: x right, z forward, so the top view shows x horizontally and z
upwards, both in metres at the same scale.
"""

from __future__ import annotations

import math
import os
from collections.abc import Sequence

import cv2
import numpy as np

from undemon.atomic import atomic_path
from undemon.errors import OutputError

__all__ = ["draw_trajectory_panel", "save_trajectory_plot"]

_GT = (60, 160, 0)      # BGR green
_PRED = (30, 30, 220)   # BGR red
_GRID = (225, 225, 225)
_TEXT = (40, 40, 40)
_FONT = cv2.FONT_HERSHEY_SIMPLEX


def _nice_step(span: float, target_ticks: int = 6) -> float:
    raw = max(span, 1e-6) / target_ticks
    mag = 10 ** math.floor(math.log10(raw))
    for m in (1, 2, 5, 10):
        if raw <= m * mag:
            return m * mag
    return 10 * mag


def _label(value: float, step: float) -> str:
    decimals = max(0, -int(math.floor(math.log10(step)))) if step < 1 else 0
    return f"{value:.{decimals}f}"


def draw_trajectory_panel(gt_xz: np.ndarray, pred_xz: np.ndarray, title: str = "",
                          size: int = 560) -> np.ndarray:
    """[size, size, 3] uint8 BGR image of the ground-truth (green) and predicted (red) x-z paths.

    gt_xz, pred_xz: [N, 2] camera positions (x, z) in metres. Axes are labelled in metres.
    """
    img = np.full((size, size, 3), 255, np.uint8)
    left, right, top, bottom = 70, 20, 40, 55
    pts = np.vstack([gt_xz, pred_xz]).astype(np.float64)
    lo = pts.min(axis=0)
    hi = pts.max(axis=0)
    span = float(max(hi[0] - lo[0], hi[1] - lo[1], 1.0)) * 1.08
    centre = (lo + hi) / 2
    x0, z0 = centre[0] - span / 2, centre[1] - span / 2
    w = size - left - right
    h = size - top - bottom
    scale = min(w, h) / span

    def to_px(xz: np.ndarray) -> np.ndarray:
        u = left + (xz[:, 0] - x0) * scale
        v = top + h - (xz[:, 1] - z0) * scale
        return np.round(np.stack([u, v], axis=1) * 16).astype(np.int32)  # 4 fractional bits

    step = _nice_step(span)
    for k in range(math.ceil(x0 / step), math.floor((x0 + span) / step) + 1):
        u = int(round(left + (k * step - x0) * scale))
        cv2.line(img, (u, top), (u, top + h), _GRID, 1)
        txt = _label(k * step, step)
        (tw, _), _ = cv2.getTextSize(txt, _FONT, 0.4, 1)
        cv2.putText(img, txt, (u - tw // 2, top + h + 16), _FONT, 0.4, _TEXT, 1, cv2.LINE_AA)
    for k in range(math.ceil(z0 / step), math.floor((z0 + span) / step) + 1):
        v = int(round(top + h - (k * step - z0) * scale))
        cv2.line(img, (left, v), (left + w, v), _GRID, 1)
        txt = _label(k * step, step)
        (tw, th), _ = cv2.getTextSize(txt, _FONT, 0.4, 1)
        cv2.putText(img, txt, (left - tw - 6, v + th // 2), _FONT, 0.4, _TEXT, 1, cv2.LINE_AA)
    cv2.rectangle(img, (left, top), (left + w, top + h), _TEXT, 1)
    cv2.putText(img, "x [m]", (left + w // 2 - 20, size - 12), _FONT, 0.5, _TEXT, 1, cv2.LINE_AA)
    cv2.putText(img, "z [m]", (6, top - 12), _FONT, 0.5, _TEXT, 1, cv2.LINE_AA)
    for path, colour in ((gt_xz, _GT), (pred_xz, _PRED)):
        px = to_px(np.asarray(path, np.float64))
        cv2.polylines(img, [px.reshape(-1, 1, 2)], False, colour, 2, cv2.LINE_AA, shift=4)
    start = to_px(np.asarray(gt_xz[:1], np.float64))[0]
    cv2.circle(img, (int(start[0]), int(start[1])), 5 * 16, _TEXT, 1, cv2.LINE_AA, shift=4)
    cv2.putText(img, title, (left, 22), _FONT, 0.55, _TEXT, 1, cv2.LINE_AA)
    for i, (name, colour) in enumerate((("ground truth", _GT), ("prediction", _PRED))):
        y = top + 16 + 18 * i
        cv2.line(img, (left + 10, y - 4), (left + 34, y - 4), colour, 2, cv2.LINE_AA)
        cv2.putText(img, name, (left + 40, y), _FONT, 0.45, _TEXT, 1, cv2.LINE_AA)
    return img


def save_trajectory_plot(path: str | os.PathLike[str],
                         panels: Sequence[tuple[str, np.ndarray, np.ndarray]], size: int = 560) -> None:
    """Write a PNG (or any OpenCV format) with one x-z panel per (title, gt [N,4,4], pred [N,4,4]).

    Panels are placed side by side; the file is written atomically.
    """
    if not panels:
        raise OutputError(f"{path}: nothing to plot")
    images = [draw_trajectory_panel(gt[:, [0, 2], 3], pred[:, [0, 2], 3], title, size)
              for title, gt, pred in panels]
    canvas = np.concatenate(images, axis=1)
    with atomic_path(path) as tmp:
        try:
            ok = cv2.imwrite(str(tmp), canvas)
        except cv2.error as exc:
            raise OutputError(f"{path}: cannot write the plot ({exc.msg.strip() or 'unknown format'})") from exc
        if not ok:
            raise OutputError(f"{path}: cannot write the plot (unknown image format?)")
