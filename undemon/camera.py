"""Pinhole camera intrinsics (numpy, torch-free).

Pixel coordinates: x right, y down, origin at the top-left image corner, intrinsics in
pixels of an image ``width`` x ``height``. Scaling an image by (sx, sy) scales fx, cx by sx
and fy, cy by sy (the KITTI / monodepth convention).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["Camera"]


@dataclass(frozen=True)
class Camera:
    """Intrinsics in pixels at resolution ``width`` x ``height``; ``source`` says where they came from."""

    fx: float
    fy: float
    cx: float
    cy: float
    width: int
    height: int
    source: str = "unspecified"

    def scaled(self, width: int, height: int) -> "Camera":
        """The same camera for the image resized to ``width`` x ``height``."""
        sx = width / self.width
        sy = height / self.height
        return Camera(self.fx * sx, self.fy * sy, self.cx * sx, self.cy * sy, int(width), int(height),
                      self.source)

    def fitted(self, width: int, height: int) -> "Camera":
        """This camera's lens on an image of ``width`` x ``height`` of another aspect ratio.

        fx scales by the width ratio (the horizontal field of view is kept) and fy = fx: square
        pixels, as a camera's own images have them. A network's training camera is usually
        recorded at the network size, where the images were squashed (KITTI 1242x375 -> 256x128:
        fx 148.7, fy 246.3 px); its lens on a 1242x375 image is fx = fy = 721.5 px, and on a 4:3
        photo fx = fy as well. The principal point keeps its relative position (cx / W, cy / H).
        For the same aspect ratio this is ``scaled``.
        """
        if self.same_aspect(width, height):
            return self.scaled(width, height)
        fx = self.fx * width / self.width
        return Camera(fx, fx, self.cx * width / self.width, self.cy * height / self.height, int(width), int(height),
                      self.source)

    def same_aspect(self, width: int, height: int, tolerance: float = 0.01) -> bool:
        """Whether ``width`` x ``height`` has this camera's aspect ratio within ``tolerance`` (relative)."""
        return abs(self.width / self.height - width / height) <= tolerance * (width / height)

    @property
    def matrix(self) -> np.ndarray:
        """The 3x3 intrinsic matrix K (float64)."""
        return np.array([[self.fx, 0.0, self.cx], [0.0, self.fy, self.cy], [0.0, 0.0, 1.0]])

    @property
    def fx_over_width(self) -> float:
        """f_x / W: resolution independent; metric depth Z = (f_x / W) * b / d for d in fraction of width."""
        return self.fx / self.width
