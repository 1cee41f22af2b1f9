"""Top-view trajectory figures (x right, z forward; metres) drawn with OpenCV (torch-free).

``draw_trajectory`` draws one path (and its ground truth): ``undemon-infer odometry``'s
``trajectory.png``, and each panel of ``undemon-eval pose --plot``
(``undemon.eval.plots.save_trajectory_panels``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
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


@dataclass(frozen=True)
class _View:
    """Where metres land on the figure: a square plot of ``plot`` pixels at (``left``, ``top``),
    ``scale`` pixels per metre about ``centre`` (x, z), ``span`` metres of the paths' extent."""

    left: int
    top: int
    plot: int
    scale: float
    centre: np.ndarray
    span: float

    def to_px(self, p: np.ndarray) -> np.ndarray:
        """[N, 2] (x, z) metres -> [N, 2] (column, row) pixels."""
        x = self.left + self.plot / 2 + (p[:, 0] - self.centre[0]) * self.scale
        y = self.top + self.plot / 2 - (p[:, 1] - self.centre[1]) * self.scale
        return np.stack([x, y], axis=1)


def _view(paths: list[np.ndarray], size: int) -> _View:
    """The view that fits every finite point of ``paths`` ([N, 3] each), with margins for the labels."""
    xz = np.concatenate([p[:, [0, 2]] for p in paths]) if len(paths[0]) else np.zeros((1, 2))
    xz = xz[np.all(np.isfinite(xz), axis=1)]
    if not len(xz):
        xz = np.zeros((1, 2))
    lo, hi = xz.min(0), xz.max(0)
    span = max(float((hi - lo).max()), 1.0)
    margin_l, margin_r, margin_t, margin_b = 70, 20, 40, 50
    plot = size - max(margin_l + margin_r, margin_t + margin_b)
    return _View(margin_l, margin_t, plot, plot / (span * 1.1), (lo + hi) / 2, span)


def _draw_grid(img: np.ndarray, v: _View, step: float, title: str) -> None:
    """The metric grid every ``step`` metres with its labels, the frame, the axis names, the title
    and a scale bar of one grid step."""
    font, size = cv2.FONT_HERSHEY_SIMPLEX, img.shape[0]
    x_lo, x_hi = v.centre[0] - v.span * 0.55, v.centre[0] + v.span * 0.55
    z_lo, z_hi = v.centre[1] - v.span * 0.55, v.centre[1] + v.span * 0.55
    for value in np.arange(math.ceil(x_lo / step) * step, x_hi, step):
        px = int(round(v.to_px(np.array([[value, 0.0]]))[0, 0]))
        cv2.line(img, (px, v.top), (px, v.top + v.plot), (225, 225, 225), 1)
        cv2.putText(img, f"{value:g}", (px - 12, v.top + v.plot + 18), font, 0.4, (80, 80, 80), 1, cv2.LINE_AA)
    for value in np.arange(math.ceil(z_lo / step) * step, z_hi, step):
        py = int(round(v.to_px(np.array([[0.0, value]]))[0, 1]))
        cv2.line(img, (v.left, py), (v.left + v.plot, py), (225, 225, 225), 1)
        cv2.putText(img, f"{value:g}", (5, py + 4), font, 0.4, (80, 80, 80), 1, cv2.LINE_AA)
    cv2.rectangle(img, (v.left, v.top), (v.left + v.plot, v.top + v.plot), (120, 120, 120), 1)
    cv2.putText(img, "x [m]", (v.left + v.plot // 2 - 15, size - 12), font, 0.5, (0, 0, 0), 1, cv2.LINE_AA)
    cv2.putText(img, "z [m]", (5, v.top - 10), font, 0.5, (0, 0, 0), 1, cv2.LINE_AA)
    cv2.putText(img, title, (v.left + 60, 25), font, 0.55, (0, 0, 0), 1, cv2.LINE_AA)
    bar = int(round(step * v.scale))
    y0 = v.top + v.plot - 12
    cv2.line(img, (v.left + 10, y0), (v.left + 10 + bar, y0), (0, 0, 0), 2)
    cv2.putText(img, f"{step:g} m", (v.left + 10, y0 - 6), font, 0.4, (0, 0, 0), 1, cv2.LINE_AA)


def _draw_paths(img: np.ndarray, v: _View, styles: list[tuple[np.ndarray, tuple[int, int, int], str]]) -> None:
    """Each path (its finite points) with a dot at its start and a square at its end, the first
    of ``styles`` on top; then the legend."""
    font = cv2.FONT_HERSHEY_SIMPLEX
    for path, colour, _ in styles[::-1]:
        finite = path[np.all(np.isfinite(path), axis=1)]
        if len(finite):
            pts = np.round(v.to_px(finite[:, [0, 2]])).astype(np.int32).reshape(-1, 1, 2)
            cv2.polylines(img, [pts], False, colour, 2, cv2.LINE_AA)
            cv2.circle(img, tuple(int(c) for c in pts[0, 0]), 5, colour, -1)
            cv2.rectangle(img, tuple(int(c) - 4 for c in pts[-1, 0]), tuple(int(c) + 4 for c in pts[-1, 0]), colour, -1)
    for i, (_, colour, label) in enumerate(styles):
        y = v.top + 18 + 18 * i
        cv2.line(img, (v.left + v.plot - 140, y - 4), (v.left + v.plot - 115, y - 4), colour, 2)
        cv2.putText(img, label, (v.left + v.plot - 108, y), font, 0.45, (0, 0, 0), 1, cv2.LINE_AA)
    cv2.putText(img, "start: dot, end: square", (v.left + 10, v.top + 18), font, 0.4, (80, 80, 80), 1, cv2.LINE_AA)


def draw_trajectory(positions: np.ndarray, gt_positions: np.ndarray | None = None, size: int = 800,
                    title: str = "trajectory (top view)") -> np.ndarray:
    """A BGR uint8 image (size x size) of the x-z path of ``positions`` [N, 3] (camera centres, metres).

    Draws a metric grid with labelled axes (x right, z up the page = forward), a scale bar, start
    and end markers, and ``gt_positions`` [M, 3] (ground truth) in green when given.
    """
    est = np.asarray(positions, np.float64).reshape(-1, 3)
    paths = [est] + ([np.asarray(gt_positions, np.float64).reshape(-1, 3)] if gt_positions is not None else [])
    view = _view(paths, size)
    img = np.full((size, size, 3), 255, np.uint8)
    _draw_grid(img, view, nice_step(view.span * 1.1), title)
    _draw_paths(img, view, list(zip(paths, (_EST, _GT), ("estimate", "ground truth"))))
    return img


def check_plot_name(path: Path) -> None:
    """Refuse, before any work, a figure name whose format is not written (OutputError, exit 3)."""
    if Path(path).suffix.lower() not in PLOT_SUFFIXES:
        raise OutputError(f"{path}: cannot write the plot in this format; use a name ending in "
                          f"{', '.join(PLOT_SUFFIXES)}")
