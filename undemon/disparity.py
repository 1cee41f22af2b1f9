"""Disparity <-> metric depth, the one numpy implementation (torch-free; DESIGN.md section 6).

Z = f_x * b / d_px: f_x in pixels and d_px in pixels of the same image, baseline b in metres.
A disparity given as a fraction of the image width d (the networks' output) is d_px = d * W.

Invalid pixels: a disparity that is not finite or not positive has no depth; the depth there
is NaN (and so is the disparity of a depth that is not finite or not positive). This is the
convention of every depth map the package writes (``STEM_depth.npy``) and reads back
(``undemon-eval depth --pred``). Ground-truth maps keep KITTI's 0 = no measurement.
The differentiable torch form for training is ``undemon.geometry.disparity``.

Example::

    depth_m = depth_from_disparity_px(disp_px, camera.fx, baseline_m)   # [H, W] float32, NaN invalid
"""

from __future__ import annotations

import numpy as np

__all__ = ["depth_from_disparity_px", "depth_from_disparity_fraction", "disparity_px_from_depth", "invalid_mask"]


def invalid_mask(values: np.ndarray) -> np.ndarray:
    """Bool map of the pixels that are not finite or not positive (no depth / no disparity there)."""
    v = np.asarray(values)
    with np.errstate(invalid="ignore"):
        return ~np.isfinite(v) | (v <= 0)


def _reciprocal_scaled(values: np.ndarray, scale: float) -> np.ndarray:
    """scale / values as float32, NaN where ``values`` is invalid (see ``invalid_mask``)."""
    v = np.asarray(values, dtype=np.float32)
    bad = invalid_mask(v)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        out = (np.float32(scale) / np.where(bad, np.float32(1), v)).astype(np.float32)
    out[bad | ~np.isfinite(out)] = np.nan
    return out


def depth_from_disparity_px(disparity_px: np.ndarray, fx_px: float, baseline_m: float) -> np.ndarray:
    """Depth (metres, float32, same shape) = fx_px * baseline_m / disparity_px; NaN where invalid."""
    return _reciprocal_scaled(disparity_px, float(fx_px) * float(baseline_m))


def depth_from_disparity_fraction(disparity: np.ndarray, fx_px: float, baseline_m: float,
                                  width: int | float) -> np.ndarray:
    """Depth (metres, float32) of a disparity given as a fraction of the image width ``width``
    (fx_px in pixels at that width); NaN where invalid."""
    return depth_from_disparity_px(np.asarray(disparity, np.float32) * np.float32(width), fx_px, baseline_m)


def disparity_px_from_depth(depth_m: np.ndarray, fx_px: float, baseline_m: float) -> np.ndarray:
    """Disparity (pixels, float32) = fx_px * baseline_m / depth_m; NaN where the depth is invalid."""
    return _reciprocal_scaled(depth_m, float(fx_px) * float(baseline_m))
