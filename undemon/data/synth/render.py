"""Render one rectified stereo frame of a scene: left and right images and the left depth map.

Pixel centres are at integer coordinates (x right, y down). Depth is the camera z of the
first surface hit along each left pixel's ray (metres; inf for sky). Colours are averaged over
``supersample`` x ``supersample`` rays per pixel and lightly blurred; the depth is always taken
at the pixel centre.
"""

from __future__ import annotations

import cv2
import numpy as np

from undemon.camera import Camera
from undemon.data.synth.rig import BASELINE_M
from undemon.data.synth.scene import Scene
from undemon.data.synth.shade import shade
from undemon.data.synth.trace import Hits, trace

__all__ = ["render_view", "render_frame", "right_pose", "to_uint8", "BLUR_SIGMA_PX"]

BLUR_SIGMA_PX = 0.5


def render_view(scene: Scene, pose: np.ndarray, camera: Camera, supersample: int = 1,
                blur_sigma: float = BLUR_SIGMA_PX) -> tuple[np.ndarray, Hits, np.ndarray]:
    """(linear RGB [H, W, 3] float32, centre-ray hits, albedo grey [H, W]) of one camera (yaw-only pose).

    The colours get a light Gaussian blur of ``blur_sigma`` pixels (lens blur; it also softens
    the aliased silhouettes of thin objects).
    """
    xs = np.arange(camera.width, dtype=np.float64)
    ys = np.arange(camera.height, dtype=np.float64)
    hits = trace(scene, pose, camera.fx, camera.fy, camera.cx, camera.cy, xs, ys)
    rgb, grey = shade(scene, hits, camera.fx, camera.fy)
    if supersample > 1:
        acc = np.zeros_like(rgb)
        offsets = (np.arange(supersample) + 0.5) / supersample - 0.5
        for oy in offsets:
            for ox in offsets:
                sub = trace(scene, pose, camera.fx, camera.fy, camera.cx, camera.cy, xs + ox, ys + oy)
                acc += shade(scene, sub, camera.fx * supersample, camera.fy * supersample)[0]
        rgb = acc / np.float32(supersample * supersample)
    if blur_sigma > 0:
        rgb = cv2.GaussianBlur(rgb, (0, 0), blur_sigma, borderType=cv2.BORDER_REPLICATE)
    return rgb, hits, grey


def to_uint8(rgb: np.ndarray, exposure: float = 1.0, rng: np.random.Generator | None = None,
             noise_sigma: float = 0.0) -> np.ndarray:
    """Linear RGB -> uint8 [H, W, 3] after the exposure gain and optional Gaussian noise (0..255 units)."""
    out = rgb * np.float32(255.0 * exposure)
    if rng is not None and noise_sigma > 0:
        out = out + rng.normal(0.0, noise_sigma, size=out.shape).astype(np.float32)
    return np.clip(np.round(out), 0, 255).astype(np.uint8)


def right_pose(pose: np.ndarray, baseline_m: float = BASELINE_M) -> np.ndarray:
    """Camera-to-world pose of the right camera: the left one moved ``baseline_m`` along its x axis."""
    out = np.array(pose, dtype=np.float64)
    out[:3, 3] = out[:3, 3] + out[:3, 0] * baseline_m
    return out


def render_frame(scene: Scene, pose: np.ndarray, camera: Camera, baseline_m: float = BASELINE_M,
                 exposure: float = 1.0, supersample: int = 1, noise_seed: int | None = None,
                 noise_sigma: float = 0.8) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(left uint8 [H, W, 3] RGB, right uint8 [H, W, 3] RGB, left depth [H, W] float32 m, inf = sky).

    ``pose``: camera-to-world 4x4 of the left camera (rotation about y only). With
    ``noise_seed`` set, Gaussian sensor noise of ``noise_sigma`` grey levels is added.
    """
    rgb_l, hits, _ = render_view(scene, pose, camera, supersample)
    rgb_r, _, _ = render_view(scene, right_pose(pose, baseline_m), camera, supersample)
    rng = None if noise_seed is None else np.random.default_rng(noise_seed)
    left = to_uint8(rgb_l, exposure, rng, noise_sigma)
    right = to_uint8(rgb_r, exposure, rng, noise_sigma)
    return left, right, hits.depth.astype(np.float32)
