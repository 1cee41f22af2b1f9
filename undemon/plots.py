"""Top-view trajectory figures (x right, z forward; metres) drawn with OpenCV (torch-free).

``draw_trajectory`` draws one path (and its ground truth): ``undemon-infer odometry``'s
``trajectory.png``, and each panel of ``undemon-eval pose --plot``
(``undemon.eval.plots.save_trajectory_panels``).
"""

from __future__ import annotations

import math
from pathlib import Path

import cv2
import numpy as np

from undemon.errors import OutputError

__all__ = ["draw_trajectory", "nice_step", "PLOT_SUFFIXES", "check_plot_name"]

#: the figure formats written (by file name)
PLOT_SUFFIXES: tuple[str, ...] = (".png", ".jpg", ".jpeg")

_EST = (40, 80, 230)  # BGR: red-orange
_GT = (60, 160, 60)  # green


def nice_step(span: float, target_ticks: int = 6) -> float:
    """A 1/2/5 x 10^k tick spacing giving about ``target_ticks`` ticks over ``span``."""
    raw = max(span, 1e-6) / target_ticks
    base = 10 ** math.floor(math.log10(raw))
    for m in (1, 2, 5, 10):
        if m * base >= raw:
            return m * base
    return 10 * base


def draw_trajectory(positions: np.ndarray, gt_positions: np.ndarray | None = None, size: int = 800,
                    title: str = "trajectory (top view)") -> np.ndarray:
    """A BGR uint8 image (size x size) of the x-z path of ``positions`` [N, 3] (camera centres, metres).

    Draws a metric grid with labelled axes (x right, z up the page = forward), a scale bar, start
    and end markers, and ``gt_positions`` [M, 3] (ground truth) in green when given.
    """
    est = np.asarray(positions, np.float64).reshape(-1, 3)
    paths = [est] + ([np.asarray(gt_positions, np.float64).reshape(-1, 3)] if gt_positions is not None else [])
    xz = np.concatenate([p[:, [0, 2]] for p in paths]) if len(est) else np.zeros((1, 2))
    xz = xz[np.all(np.isfinite(xz), axis=1)]
    if not len(xz):
        xz = np.zeros((1, 2))
    lo, hi = xz.min(0), xz.max(0)
    span = max(float((hi - lo).max()), 1.0)
    centre = (lo + hi) / 2
    margin_l, margin_r, margin_t, margin_b = 70, 20, 40, 50
    plot = size - max(margin_l + margin_r, margin_t + margin_b)
    scale = plot / (span * 1.1)  # pixels per metre

    def to_px(p: np.ndarray) -> np.ndarray:
        x = margin_l + plot / 2 + (p[:, 0] - centre[0]) * scale
        y = margin_t + plot / 2 - (p[:, 1] - centre[1]) * scale
        return np.stack([x, y], axis=1)

    img = np.full((size, size, 3), 255, np.uint8)
    step = nice_step(span * 1.1)
    font = cv2.FONT_HERSHEY_SIMPLEX
    x_lo, x_hi = centre[0] - span * 0.55, centre[0] + span * 0.55
    z_lo, z_hi = centre[1] - span * 0.55, centre[1] + span * 0.55
    for value in np.arange(math.ceil(x_lo / step) * step, x_hi, step):
        px = int(round(to_px(np.array([[value, 0.0]]))[0, 0]))
        cv2.line(img, (px, margin_t), (px, margin_t + plot), (225, 225, 225), 1)
        cv2.putText(img, f"{value:g}", (px - 12, margin_t + plot + 18), font, 0.4, (80, 80, 80), 1, cv2.LINE_AA)
    for value in np.arange(math.ceil(z_lo / step) * step, z_hi, step):
        py = int(round(to_px(np.array([[0.0, value]]))[0, 1]))
        cv2.line(img, (margin_l, py), (margin_l + plot, py), (225, 225, 225), 1)
        cv2.putText(img, f"{value:g}", (5, py + 4), font, 0.4, (80, 80, 80), 1, cv2.LINE_AA)
    cv2.rectangle(img, (margin_l, margin_t), (margin_l + plot, margin_t + plot), (120, 120, 120), 1)
    cv2.putText(img, "x [m]", (margin_l + plot // 2 - 15, size - 12), font, 0.5, (0, 0, 0), 1, cv2.LINE_AA)
    cv2.putText(img, "z [m]", (5, margin_t - 10), font, 0.5, (0, 0, 0), 1, cv2.LINE_AA)
    cv2.putText(img, title, (margin_l + 60, 25), font, 0.55, (0, 0, 0), 1, cv2.LINE_AA)
    bar = int(round(step * scale))  # scale bar: one tick spacing
    y0 = margin_t + plot - 12
    cv2.line(img, (margin_l + 10, y0), (margin_l + 10 + bar, y0), (0, 0, 0), 2)
    cv2.putText(img, f"{step:g} m", (margin_l + 10, y0 - 6), font, 0.4, (0, 0, 0), 1, cv2.LINE_AA)
    styles = list(zip(paths, (_EST, _GT), ("estimate", "ground truth")))
    for path, colour, _ in styles[::-1]:  # the estimate drawn last, on top
        finite = path[np.all(np.isfinite(path), axis=1)]
        if len(finite):
            pts = np.round(to_px(finite[:, [0, 2]])).astype(np.int32).reshape(-1, 1, 2)
            cv2.polylines(img, [pts], False, colour, 2, cv2.LINE_AA)
            cv2.circle(img, tuple(int(v) for v in pts[0, 0]), 5, colour, -1)
            cv2.rectangle(img, tuple(int(v) - 4 for v in pts[-1, 0]), tuple(int(v) + 4 for v in pts[-1, 0]), colour, -1)
    for i, (_, colour, label) in enumerate(styles):
        y = margin_t + 18 + 18 * i
        cv2.line(img, (margin_l + plot - 140, y - 4), (margin_l + plot - 115, y - 4), colour, 2)
        cv2.putText(img, label, (margin_l + plot - 108, y), font, 0.45, (0, 0, 0), 1, cv2.LINE_AA)
    cv2.putText(img, "start: dot, end: square", (margin_l + 10, margin_t + 18), font, 0.4, (80, 80, 80), 1,
                cv2.LINE_AA)
    return img


def check_plot_name(path: Path) -> None:
    """Refuse, before any work, a figure name whose format is not written (OutputError, exit 3)."""
    if Path(path).suffix.lower() not in PLOT_SUFFIXES:
        raise OutputError(f"{path}: cannot write the plot in this format; use a name ending in "
                          f"{', '.join(PLOT_SUFFIXES)}")
