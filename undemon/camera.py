"""Pinhole camera intrinsics (numpy, torch-free).

Pixel coordinates (one convention for every camera operation in undemon): x right, y down,
pixel centres at integer coordinates, so the top-left pixel's centre is (0, 0) and its outer
corner is (-0.5, -0.5); intrinsics are in pixels of an image ``width`` x ``height``. The renderer
casts pixel i's ray through x = i, the warps sample pixel i at x = i, and a flip maps cx to
W - 1 - cx. Resizing an image by (sx, sy) the way ``cv2.resize`` does (pixel edges onto pixel
edges) scales the focal lengths by sx, sy and moves the principal point by the same rule as any
pixel coordinate: ``cx' = (cx + 0.5) * sx - 0.5`` (``resized_coordinate``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["Camera", "resized_coordinate"]


def resized_coordinate(x: float, scale: float) -> float:
    """Pixel coordinate ``x`` (integer pixel centres) after resizing the image by ``scale``."""
    return (x + 0.5) * scale - 0.5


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

    def scaled(self, width: int, height: int) -> Camera:
        """The same camera for the image resized to ``width`` x ``height``."""
        sx = width / self.width
        sy = height / self.height
        return Camera(self.fx * sx, self.fy * sy, resized_coordinate(self.cx, sx), resized_coordinate(self.cy, sy),
                      int(width), int(height), self.source)

    def fitted(self, width: int, height: int) -> Camera:
        """This camera's lens on an image of ``width`` x ``height``: fx scaled by the width, fy = fx.

        The horizontal field of view is kept and the pixels are square, as a camera's own images
        have them, whatever the aspect ratio (one rule, with no jump at the training aspect ratio).
        A network's training camera is usually recorded at the network size, where the images were
        squashed (KITTI 1242x375 -> 256x128: fx 148.7, fy 246.3 px); its lens on a 1242x375 image
        is fx = fy = 721.5 px, on a 512x256 image fx = fy = 297.4 px, and on a 4:3 photo fx = fy
        as well. The principal point keeps its relative position in the image
        ((cx + 0.5) / W, (cy + 0.5) / H).
        """
        fx = self.fx * width / self.width
        return Camera(fx, fx, resized_coordinate(self.cx, width / self.width),
                      resized_coordinate(self.cy, height / self.height), int(width), int(height), self.source)

    def same_aspect(self, width: int, height: int, tolerance: float = 0.01) -> bool:
        """Whether ``width`` x ``height`` has this camera's aspect ratio within ``tolerance`` (relative)."""
        return abs(self.width / self.height - width / height) <= tolerance * (width / height)

    @property
    def matrix(self) -> np.ndarray:
        """The 3x3 intrinsic matrix K (float64)."""
        return np.array([[self.fx, 0.0, self.cx], [0.0, self.fy, self.cy], [0.0, 0.0, 1.0]])

