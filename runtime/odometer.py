"""Streaming odometry of any method (``undemon.odometry_methods``) behind one push / finish interface.

``make_odometer(method, pose_source, depth)`` gives ``Odometry`` (the pose network's steps) for
"network", else a ``DepthOdometer``: the depth network run on each frame, its disparity fed to
``GeometricOdometry``. Both take frames one at a time (``push(frame, prepared=None, name=None)``
-> the camera-to-world poses [4, 4] that became known) and end with ``finish(name)``.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from undemon.camera import Camera
from undemon.errors import BadInputError
from undemon.odometry_methods import CHOICES, FALLBACK
from undemon.runtime.depth import DepthEstimator, camera_for_image
from undemon.runtime.geometric import GeometricOdometry, GeometricSettings
from undemon.runtime.odometry import Odometry, PoseSource

__all__ = ["check_method", "DepthOdometer", "make_odometer", "needs_depth", "push_with_depth"]


def check_method(method: str) -> str:
    """``method`` when it is one of ``undemon.odometry_methods.CHOICES``; else a one-line BadInputError."""
    if method not in CHOICES:
        raise BadInputError(f"odometry method must be one of {', '.join(CHOICES)}, got {method!r}")
    return method


def needs_depth(method: str) -> bool:
    """Whether ``method`` runs the depth network on every frame (every method but "network")."""
    return check_method(method) != "network"


def push_with_depth(geometric: GeometricOdometry, depth: DepthEstimator, frame: np.ndarray,
                    camera: Camera | None, name: str | None = None, prepared: Any = None) -> list[np.ndarray]:
    """Run ``depth`` on ``frame`` and push both to ``geometric``; ``camera``: the frame's intrinsics
    (None: the depth model's training camera fitted to the frame). Returns the poses that became known."""
    label = name or f"frame {geometric.frames_pushed}"
    x = depth.network_input(frame, name=label)
    h, w = np.asarray(frame).shape[:2]
    cam = camera_for_image(camera, depth.metadata.camera, w, h)
    return geometric.push(frame, depth.run_network(x), cam, depth.metadata.baseline_m, prepared, label)


class DepthOdometer:
    """``GeometricOdometry`` whose disparity comes from ``depth`` (one network run per frame).

    ``camera``: the frames' intrinsics (any size of the frames' aspect ratio); None: the depth
    model's training camera fitted to the first frame (``camera_for_image``).
    """

    def __init__(self, source: PoseSource, depth: DepthEstimator, method: str = "auto",
                 camera: Camera | None = None, settings: GeometricSettings | None = None) -> None:
        self.geometric = GeometricOdometry(source, settings, FALLBACK[check_method(method)])
        self.depth = depth
        self.camera = camera

    @property
    def frames_pushed(self) -> int:
        """Frames pushed so far."""
        return self.geometric.frames_pushed

    def push(self, frame: np.ndarray, prepared: Any = None, name: str | None = None) -> list[np.ndarray]:
        """Add the next frame (RGB, grey or RGBA array); returns the poses that became known."""
        return push_with_depth(self.geometric, self.depth, frame, self.camera, name, prepared)

    def finish(self, name: object = "the sequence") -> list[np.ndarray]:
        """Ends the stream (``GeometricOdometry.finish``)."""
        return self.geometric.finish(name)

    def summary(self) -> str:
        """Which method gave how many steps (``GeometricOdometry.summary``)."""
        return self.geometric.summary()


def make_odometer(method: str, source: PoseSource, depth: DepthEstimator | None = None,
                  camera: Camera | None = None, both_directions: bool = False) -> Odometry | DepthOdometer:
    """The streaming odometry of ``method``: ``Odometry(source, both_directions)`` for "network",
    else a ``DepthOdometer`` (``depth`` required; ``both_directions`` applies to the network only)."""
    if check_method(method) == "network":
        return Odometry(source, both_directions)
    if depth is None:
        raise ValueError(f"odometry method {method!r} needs a depth estimator")
    return DepthOdometer(source, depth, method, camera)
