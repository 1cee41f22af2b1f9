"""Estimators: what the job runner (``undemon.runtime.job``) runs on each frame.

``DepthFrames``: the depth network per frame -> ``DepthResult`` (``undemon-infer depth``).
``MotionFrames``: a sequence's motion by any odometry method (``undemon.odometry_methods``), with
the depth network where the method or an output needs it -> ``MotionResult`` per frame: that frame's
depth (or None) and the camera-to-world poses that became known with it (a pose can come one or more
frames later than its frame: the pose network waits for a full window, the geometric steps run one
frame behind on a worker thread). ``finish`` gives the last poses at the end of the sequence.

Each estimator splits its work as the runner's threads do: ``network_input`` on the decoding
threads (thread-safe), ``run`` on the calling thread in frame order, ``result`` on the writer
thread (resizing the disparity to the image, metres).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from undemon.camera import Camera
from undemon.odometry_methods import FALLBACK
from undemon.runtime.depth import DepthEstimator, DepthResult
from undemon.runtime.geometric import GeometricOdometry
from undemon.runtime.motion import PoseNetSource
from undemon.runtime.odometry import Odometry, PoseSource, check_frame_size
from undemon.runtime.sources import Frame

__all__ = ["DepthFrames", "IndexedPose", "MotionResult", "MotionFrames"]


class DepthFrames:
    """The depth network on each frame: ``result`` is the frame's ``DepthResult`` at its size."""

    def __init__(self, depth: DepthEstimator) -> None:
        self.depth = depth

    def network_input(self, image: np.ndarray, *, name: str) -> np.ndarray:
        """[1, 3, H_net, W_net] float32 network input of ``image``."""
        return self.depth.network_input(image, name=name)

    def run(self, frame: Frame, x: np.ndarray, camera: Camera) -> np.ndarray:
        """Disparity (fraction of width), (H_net, W_net) float32."""
        return self.depth.run_network(x)

    def result(self, raw: np.ndarray, width: int, height: int, camera: Camera) -> DepthResult:
        """Depth (metres) at ``width`` x ``height``."""
        return self.depth.result(raw, width, height, camera)

    def finish(self) -> None:
        """Nothing comes after the last frame."""
        return None


@dataclass(frozen=True)
class IndexedPose:
    """Camera-to-world pose [4, 4] float64 (metres) of frame ``index`` of the sequence."""

    index: int
    pose: np.ndarray


@dataclass(frozen=True)
class MotionResult:
    """One frame's results: its depth (None when no output needs it) and the poses that became known."""

    depth: DepthResult | None = None
    poses: list[IndexedPose] = field(default_factory=list)


@dataclass(frozen=True)
class _Input:
    """A frame's network inputs: the depth network's (or None) and the pose network's (or None)."""

    depth: np.ndarray | None
    pose: Any


def _same_network_input(depth: DepthEstimator, pose_source: PoseSource) -> bool:
    """Whether the pose network's per-frame input is the depth network's (same size and channel
    order, both ``to_network_input``), so that one resize serves both."""
    if not isinstance(pose_source, PoseNetSource):
        return False
    d, p = depth.metadata, pose_source.model.metadata
    return (d.input_height, d.input_width) == (p.input_height, p.input_width) and pose_source.order == "rgb"


class MotionFrames:
    """A sequence's motion, frame by frame (see the module docstring).

    Args:
        pose_source: the pose network (``PoseNetSource``) or any ``PoseSource``.
        method: "network" (the pose network's steps, chained by ``Odometry``), "geometric" or "auto"
            (``GeometricOdometry`` on the depth network's depth; the steps measured on a worker thread).
        depth: the depth estimator: needed by the geometric methods and by ``depth_results``.
        depth_results: give each frame's depth in its result (depth files, a map).
        both_directions: average each step's two estimates (the network's steps only).
        sequence_name: how an error at the end names the sequence (too few frames).
    """

    def __init__(self, pose_source: PoseSource, method: str = "network", depth: DepthEstimator | None = None,
                 depth_results: bool = False, both_directions: bool = False,
                 sequence_name: object = "the sequence") -> None:
        self.geometric = method != "network"
        if (self.geometric or depth_results) and depth is None:
            raise ValueError("geometric odometry and depth results need a depth estimator")
        self.pose_source, self.depth, self.depth_results = pose_source, depth, depth_results
        self.odometer: Odometry | GeometricOdometry = (
            GeometricOdometry(pose_source, fallback=FALLBACK[method], pipelined=True) if self.geometric
            else Odometry(pose_source, both_directions))
        # the pose network's inputs, unless it never runs (geometric: the previous step where geometry fails)
        self.prepare_pose = isinstance(pose_source, PoseNetSource) and FALLBACK.get(method) != "previous"
        self.shares_input = depth is not None and self.prepare_pose and _same_network_input(depth, pose_source)
        self.size: tuple[int, int] | None = None
        self.camera: Camera | None = None  # the first frame's
        self.emitted = 0
        self.sequence_name = sequence_name

    def network_input(self, image: np.ndarray, *, name: str) -> _Input:
        """The depth network's input and the pose network's (one resize when they are the same)."""
        x_depth = self.depth.network_input(image, name=name) if self.depth is not None else None
        if x_depth is not None and self.shares_input:
            return _Input(x_depth, self.pose_source.prepared_from(x_depth))
        # PoseNetSource.prepare is a pure function of the frame; any other source's prepare runs in
        # frame order on the calling thread (Odometry.push), as the PoseSource protocol promises
        pose = self.pose_source.prepare(image) if self.prepare_pose else None
        return _Input(x_depth, pose)

    def run(self, frame: Frame, x: _Input, camera: Camera) -> tuple[np.ndarray | None, list[IndexedPose]]:
        """(disparity or None, the poses that became known); a frame of another size than the first
        is refused before its outputs (``check_frame_size``)."""
        assert frame.image is not None
        self.size = check_frame_size(self.size, frame.image, frame.label)
        self.camera = self.camera or camera
        disparity = self.depth.run_network(x.depth) if self.depth is not None else None
        if self.geometric:
            assert self.depth is not None
            poses = self.odometer.push(frame.image, disparity, camera, self.depth.metadata.baseline_m, x.pose,
                                       frame.label)
        else:
            poses = self.odometer.push(frame.image, x.pose, frame.label)
        return (disparity if self.depth_results else None), self._indexed(poses)

    def result(self, raw: tuple[np.ndarray | None, list[IndexedPose]], width: int, height: int,
               camera: Camera) -> MotionResult:
        """The frame's depth at its size (when asked for) and its poses."""
        disparity, poses = raw
        depth = None if disparity is None or self.depth is None else self.depth.result(disparity, width, height, camera)
        return MotionResult(depth, poses)

    def finish(self) -> MotionResult:
        """The last poses (BadInputError: fewer frames than the pose network's window)."""
        return MotionResult(None, self._indexed(self.odometer.finish(self.sequence_name)))

    def summary(self) -> str:
        """Which method gave how many steps."""
        if self.geometric:
            assert isinstance(self.odometer, GeometricOdometry)
            return self.odometer.summary()
        return f"steps: pose network {max(self.emitted - 1, 0)}"

    def _indexed(self, poses: list[np.ndarray]) -> list[IndexedPose]:
        out = [IndexedPose(self.emitted + i, np.asarray(p, dtype=np.float64).copy()) for i, p in enumerate(poses)]
        self.emitted += len(out)
        return out
