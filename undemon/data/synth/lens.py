"""Camera and lens effects applied to rendered images: vignetting, blur, sensor noise, JPEG (numpy + OpenCV).

A ``Lens`` is drawn once per drive (the camera does not change within a drive); per frame the
noise level and, where the drive is JPEG compressed, the quality vary a little. The effects
only change pixel values: depth, poses and velodyne stay exact. Both cameras of the rig share the
lens (the same vignetting, blur and compression); their noise draws differ.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

__all__ = ["Lens", "draw_lens", "apply_lens", "PLAIN"]


@dataclass(frozen=True)
class Lens:
    """``vignette``: light fall-off at the image corners (0 = none, 0.4 = 40 % darker); ``blur_px``:
    Gaussian sigma at 1242 px width (scaled with the width); ``noise``: (lo, hi) grey levels of
    sensor noise per frame (signal-dependent part included); ``jpeg``: (lo, hi) quality per frame,
    or None for no compression."""

    vignette: float = 0.0
    blur_px: float = 0.0
    noise: tuple[float, float] = (0.8, 0.8)
    jpeg: tuple[int, int] | None = None


PLAIN = Lens()


def draw_lens(rng: np.random.Generator) -> Lens:
    """A random lens: vignetting 0-35 %, blur 0-1.2 px (KITTI width), noise 0.5-3.5 grey levels,
    JPEG at quality 55-95 for half of the drives."""
    vignette = float(rng.uniform(0.0, 0.35))
    blur = float(rng.uniform(0.0, 1.2)) if rng.random() < 0.8 else 0.0
    lo = float(rng.uniform(0.5, 2.0))
    noise = (lo, lo + float(rng.uniform(0.0, 1.5)))
    q = int(rng.integers(55, 90))
    jpeg = (q, min(q + int(rng.integers(0, 10)), 95)) if rng.random() < 0.5 else None
    return Lens(vignette=vignette, blur_px=blur, noise=noise, jpeg=jpeg)


def _vignette_gain(height: int, width: int, strength: float) -> np.ndarray:
    """[H, W, 1] float32 gain, 1 at the centre and 1 - strength at the corners (cos^4-like)."""
    y = (np.arange(height, dtype=np.float32) - (height - 1) / 2) / ((height - 1) / 2 + 1e-6)
    x = (np.arange(width, dtype=np.float32) - (width - 1) / 2) / ((width - 1) / 2 + 1e-6)
    r2 = (x[None, :] ** 2 * (width / max(height, 1)) ** 2 + y[:, None] ** 2) / (1 + (width / max(height, 1)) ** 2)
    return (1.0 - strength * r2 ** 1.5)[..., None].astype(np.float32)


def apply_lens(rgb: np.ndarray, lens: Lens, exposure: float, rng: np.random.Generator) -> np.ndarray:
    """Linear RGB [H, W, 3] float32 -> uint8 [H, W, 3]: blur, vignetting, exposure, noise, rounding, JPEG."""
    H, W = rgb.shape[:2]
    out = rgb
    sigma = lens.blur_px * W / 1242.0
    if sigma > 0.05:
        out = cv2.GaussianBlur(out, (0, 0), sigma, borderType=cv2.BORDER_REPLICATE)
    if lens.vignette > 0:
        out = out * _vignette_gain(H, W, lens.vignette)
    out = out * np.float32(255.0 * exposure)
    level = float(rng.uniform(*lens.noise))
    # Shot noise grows with the signal: sigma^2 = level^2 (read) + 0.02 * value (photon).
    sd = np.sqrt(np.float32(level * level) + np.float32(0.02) * np.clip(out, 0, 255))
    out = out + rng.standard_normal(size=out.shape, dtype=np.float32) * sd
    img = np.clip(np.round(out), 0, 255).astype(np.uint8)
    if lens.jpeg is not None:
        quality = int(rng.integers(lens.jpeg[0], lens.jpeg[1] + 1))
        ok, buf = cv2.imencode(".jpg", img[..., ::-1], [cv2.IMWRITE_JPEG_QUALITY, quality])
        if ok:
            img = np.ascontiguousarray(cv2.imdecode(buf, cv2.IMREAD_COLOR)[..., ::-1])
    return img
