"""The public Python API: load a model once, then depth of images and odometry of sequences.

    import undemon.runtime as ud
    model = ud.Model.load()                        # the bundled model; backend/precision "auto"
    result = model.depth("samples/street.png")     # DepthResult: depth_m (H, W) metres, NaN = invalid
    traj = model.odometry("samples/sequence")      # Trajectory: poses (N, 4, 4) camera-to-world, metres

Images are file paths or arrays (RGB (H, W, 3), gray, RGBA; uint8, uint16 or float in [0, 1]).
The depth and pose networks are opened on first use and kept.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from undemon.camera import Camera
from undemon.errors import BadInputError
from undemon.odometry_methods import DEFAULT as DEFAULT_METHOD
from undemon.runtime.bundle import ModelBundle
from undemon.runtime.depth import DepthEstimator, DepthResult
from undemon.runtime.estimators import MotionFrames
from undemon.runtime.image import ChannelOrder, read_image
from undemon.runtime.inputs import open_sequence
from undemon.runtime.motion import PoseNetSource
from undemon.runtime.odometer import DepthOdometer, check_method, make_odometer, needs_depth
from undemon.runtime.odometry import Odometry, check_frame_count, check_sequence_length
from undemon.runtime.odometry_job import run_odometry
from undemon.runtime.pose_sinks import FrameNames
from undemon.runtime.pose_sinks import Trajectory as TrajectorySink
from undemon.runtime.sources import CameraRule, FrameList, FrameSource, ImageFile
from undemon.trajectory import path_length

__all__ = ["Model", "Trajectory", "ImageLike"]

ImageLike = str | os.PathLike[str] | np.ndarray


@dataclass(frozen=True)
class Trajectory:
    """Camera-to-world poses of a sequence.

    Attributes:
        poses: (N, 4, 4) float64; frame 0 = identity; x right, y down, z forward; metres.
        names: a name per frame (file stem, or the index for arrays).
    """

    poses: np.ndarray
    names: tuple[str, ...]

    @property
    def positions(self) -> np.ndarray:
        """(N, 3) camera centres in frame 0's coordinates (metres)."""
        return self.poses[:, :3, 3]

    @property
    def path_length_m(self) -> float:
        """Length of the camera path (metres)."""
        return path_length(self.poses)


def _image(image: ImageLike) -> np.ndarray:
    return np.asarray(image) if isinstance(image, np.ndarray) else read_image(image)


class Model:
    """A model folder (or the bundled model) on one backend and precision; see ``Model.load``."""

    def __init__(self, path: str | os.PathLike[str] | None, backend: str, precision: str,
                 threads: int | None, mirror_average: bool = False, both_directions: bool = False,
                 centre_principal_point: bool = False) -> None:
        self.path = None if path is None else Path(path)
        self.backend, self.precision, self.threads = backend, precision, threads
        self.mirror_average, self.both_directions = mirror_average, both_directions
        self.centre_principal_point = centre_principal_point
        self._depth: DepthEstimator | None = None
        self._pose: PoseNetSource | None = None
        self._lines: dict[str, str] = {}

    @classmethod
    def load(cls, path: str | os.PathLike[str] | None = None, *, backend: str = "auto", precision: str = "auto",
             threads: int | None = None, mirror_average: bool = False, both_directions: bool = False,
             centre_principal_point: bool = False) -> Model:
        """The model in ``path`` (an ``undemon-export`` folder; None: the bundled model).

        ``backend`` "auto" / "onnxruntime" / "openvino", ``precision`` "auto" / "fp32" / "bf16" /
        "int8" (``undemon.runtime.backends``); the depth network is opened here (errors show at
        once), the pose network on the first ``odometry`` call. ``mirror_average``: both networks
        also run on the mirrored images and average (``undemon.runtime.mirror``; twice the network
        time); ``both_directions``: each odometry step is the mean of its two estimates (``Odometry``);
        ``centre_principal_point``: the pose network sees its frames shifted so that the training
        camera's principal point lies on the image centre (``undemon.runtime.centring``).
        """
        model = cls(path, backend, precision, threads, mirror_average, both_directions, centre_principal_point)
        model._depth_estimator()
        return model

    def _bundle(self, kind: str) -> ModelBundle:
        bundle = ModelBundle.load(self.path, need=(kind,), threads=self.threads, backend=self.backend,
                                  precision=self.precision)
        self._lines[kind] = bundle.describe()
        return bundle

    def _depth_estimator(self) -> DepthEstimator:
        if self._depth is None:
            self._depth = DepthEstimator(self._bundle("disp"), mirror_average=self.mirror_average)
        return self._depth

    def _pose_source(self) -> PoseNetSource:
        if self._pose is None:
            self._pose = PoseNetSource(self._bundle("pose"), mirror_average=self.mirror_average,
                                       centre_principal_point=self.centre_principal_point)
        return self._pose

    def depth_estimator(self) -> DepthEstimator:
        """The depth network (opened at ``load``) as a ``DepthEstimator``."""
        return self._depth_estimator()

    def pose_source(self) -> PoseNetSource:
        """The pose network (opened on first use) as a ``PoseSource``, for streaming odometry:
        ``undemon.runtime.odometry.Odometry(model.pose_source())`` takes frames one at a time."""
        return self._pose_source()

    def describe(self) -> str:
        """Which backend and precision each opened network runs, one line per network."""
        return "\n".join(self._lines.values())

    def depth(self, image: ImageLike, camera: Camera | None = None, order: ChannelOrder = "rgb") -> DepthResult:
        """Metric depth of one image at its own size.

        Args:
            image: a file path or an array (``order`` "bgr" for arrays from ``cv2.imread``).
            camera: its intrinsics (at its size, or another size of the same aspect ratio); None:
                for a file path, the KITTI calibration file where the KITTI layouts put it (as
                ``undemon-infer depth`` finds it, ``undemon.runtime.sources.ImageFile``),
                else the model's training camera scaled to the image.
        """
        estimator = self._depth_estimator()
        if isinstance(image, np.ndarray):
            return estimator(image, camera, order)
        frame = next(ImageFile(image).frames(CameraRule(None, estimator.metadata.camera)))
        array = frame.read()
        if camera is None:  # the file's camera, as undemon-infer depth resolves it
            h, w = array.shape[:2]
            camera = frame.camera.at(w, h)
        return estimator(array, camera, order)

    def odometer(self, method: str = DEFAULT_METHOD, camera: Camera | None = None) -> Odometry | DepthOdometer:
        """A streaming odometry of ``method`` ("auto", "geometric", "network"; ``undemon.odometry_methods``):
        ``push(frame, name=...)`` -> the poses that became known, ``finish()`` the rest. ``camera``: the
        frames' intrinsics for the geometric methods (None: the training camera fitted to the frames)."""
        depth = self._depth_estimator() if needs_depth(method) else None
        return make_odometer(method, self._pose_source(), depth, camera, self.both_directions)

    def odometry(self, frames: str | os.PathLike[str] | Sequence[ImageLike],
                 method: str = DEFAULT_METHOD, camera: Camera | None = None) -> Trajectory:
        """Camera-to-world trajectory of a sequence: a folder (KITTI sequence, KITTI raw drive, or
        frames in natural order), a video file, or a list of paths / arrays in time order.

        The pose network's translations are metric by training (the stereo baseline); it takes no
        intrinsics (the geometric methods do, through the depth network). Fewer frames than the pose model's window
        (its snippet length) are refused before any frame is decoded (BadInputError).
        ``method``: "auto" (the default: each step measured from tracked corners and the depth
        network's depth, the pose network's step where that fails), "geometric" (the previous
        step there) or "network" (the pose network's steps); the geometric methods take a folder's
        KITTI calibration file where there is one, else the training camera fitted to the frames;
        ``camera`` (a list of frames only): the frames' intrinsics instead (any size of their aspect
        ratio).
        """
        check_method(method)
        pose_source = self._pose_source()
        if isinstance(frames, (str, os.PathLike)):
            if camera is not None:
                raise BadInputError("a sequence folder or video takes its camera from its calibration file; "
                                    "give a camera with a list of frames")
            seq = open_sequence(frames)
            check_sequence_length(seq, pose_source.snippet)
            source: FrameSource = seq.frame_source
            name: object = seq.source
        else:
            items = [f if isinstance(f, (str, os.PathLike)) else _image(f) for f in frames]
            check_frame_count(len(items), pose_source.snippet, "the frame list")
            source = FrameList(items, camera)
            name = "the frame list"
        depth = self._depth_estimator() if needs_depth(method) else None
        motion = MotionFrames(pose_source, method, depth, both_directions=self.both_directions, sequence_name=name)
        trajectory, names = TrajectorySink(), FrameNames()
        run_odometry(source, motion, [trajectory, names])
        return Trajectory(trajectory.poses, tuple(names.names))
