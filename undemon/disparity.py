"""Disparity <-> metric depth, the one numpy implementation (torch-free; docs/DESIGN.md section 8).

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

__all__ = ["depth_from_disparity_px", "depth_from_disparity_fraction", "disparity_px_from_depth", "invalid_mask",
           "disparity_and_depth"]


def invalid_mask(values: np.ndarray) -> np.ndarray:
    """Bool map of the pixels that are not finite or not positive (no depth / no disparity there)."""
    v = np.asarray(values)
    with np.errstate(invalid="ignore"):
        return ~np.isfinite(v) | (v <= 0)


def _reciprocal_scaled_mask(values: np.ndarray, scale: float) -> tuple[np.ndarray, np.ndarray | None]:
    """(scale / values as float32 with NaN where invalid, the bool map of those pixels or None
    when there are none). Invalid: ``values`` not finite or not positive, or a quotient that is
    not finite and positive (overflow).

    One division and two comparisons per pixel for a positive finite ``scale`` (the usual case,
    a few times cheaper than masking first): for x = scale / v, 0 < x < inf holds exactly when v
    is positive and finite (NaN, v <= 0 and v = inf give NaN, x <= 0 or x = 0) and the quotient
    did not overflow.
    """
    v = np.asarray(values, dtype=np.float32)
    s = np.float32(scale)
    if not (np.isfinite(s) and s > 0):  # the general form, for any scale
        bad = invalid_mask(v)
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            out = (s / np.where(bad, np.float32(1), v)).astype(np.float32)
        bad |= ~np.isfinite(out)
    else:
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            out = np.divide(s, v, dtype=np.float32)
            bad = ~(out > 0)
            bad |= out == np.inf
    if not bad.any():
        return out, None
    out[bad] = np.nan
    return out, bad


def _reciprocal_scaled(values: np.ndarray, scale: float) -> np.ndarray:
    """scale / values as float32, NaN where ``values`` is invalid (see ``invalid_mask``)."""
    return _reciprocal_scaled_mask(values, scale)[0]


def disparity_and_depth(disparity: np.ndarray, width: int | float, fx_px: float,
                        baseline_m: float) -> tuple[np.ndarray, np.ndarray, int]:
    """(disparity in pixels, depth in metres, number of invalid pixels): both maps float32 (H, W)
    with NaN at the same invalid pixels, from a disparity given as a fraction of the image width
    ``width`` (fx_px in pixels at that width)."""
    disparity_px = np.multiply(disparity, np.float32(width), dtype=np.float32)
    depth, bad = _reciprocal_scaled_mask(disparity_px, float(fx_px) * float(baseline_m))
    if bad is None:
        return disparity_px, depth, 0
    disparity_px[bad] = np.nan
    return disparity_px, depth, int(np.count_nonzero(bad))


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
