"""Metric depth from one image: disparity network -> disparity (px) and depth (m) at input size.

Disparity d is a fraction of image width, so the network's d (at its own size) resized to the
input image is still valid there: disparity_px = d * W_in and, with f_x in pixels of the input
image and b the training rig's baseline (metres, from the model metadata),
depth_m = f_x * b / disparity_px (docs/DESIGN.md section 8).
"""

from __future__ import annotations

import os
from dataclasses import dataclass

import numpy as np

from undemon.camera import Camera
from undemon.disparity import disparity_and_depth
from undemon.errors import BadInputError, ModelError
from undemon.runtime.bundle import ModelBundle, OnnxModel, wrong_kind
from undemon.runtime.image import ChannelOrder, read_image, resize, to_network_input
from undemon.runtime.intrinsics import default_camera
from undemon.runtime.mirror import mirror_blend

__all__ = ["DepthResult", "DepthEstimator", "estimate_depth", "depth_from_disparity", "camera_for_image"]


@dataclass(frozen=True)
class DepthResult:
    """Depth of one image at its own resolution (H, W); NaN marks invalid pixels.

    Attributes:
        disparity_px: (H, W) float32 disparity in pixels of the input image.
        depth_m: (H, W) float32 metric depth in metres.
        camera: the intrinsics used, at the input resolution (``camera.source`` says from where).
        baseline_m: the stereo baseline the metric scale follows (metres).
        invalid_count: the number of NaN pixels of ``depth_m`` when known (None: counted on request).
    """

    disparity_px: np.ndarray
    depth_m: np.ndarray
    camera: Camera
    baseline_m: float
    invalid_count: int | None = None

    @property
    def valid(self) -> np.ndarray:
        """(H, W) bool: pixels with a finite, positive depth."""
        return np.isfinite(self.depth_m)

    @property
    def n_invalid(self) -> int:
        """Number of invalid pixels (non-finite or non-positive disparity): ``invalid_count``, as
        counted when the depth was computed, or counted now."""
        if self.invalid_count is not None:
            return self.invalid_count
        return int(self.depth_m.size - np.count_nonzero(self.valid))


def camera_for_image(camera: Camera | None, fallback: Camera, width: int, height: int) -> Camera:
    """``camera`` (or ``fallback``, the training camera, fitted) at ``width`` x ``height``.

    A camera given at another resolution of the same aspect ratio (within 1%) is scaled;
    one that does not fit the image is refused with BadInputError. The training camera fits
    any image (``undemon.runtime.intrinsics.default_camera``: square pixels: fy = fx).
    """
    cam = fallback if camera is None else camera
    values = (cam.fx, cam.fy, cam.cx, cam.cy)
    if not all(np.isfinite(values)) or cam.fx <= 0 or cam.fy <= 0 or cam.width <= 0 or cam.height <= 0:
        raise BadInputError(f"camera ({cam.source}): intrinsics must be finite with fx, fy > 0, got "
                            f"fx={cam.fx} fy={cam.fy} cx={cam.cx} cy={cam.cy} at {cam.width}x{cam.height}")
    if camera is None:  # the training camera: fitted, square pixels (undemon.runtime.intrinsics)
        return default_camera(cam, width, height)
    if (cam.width, cam.height) == (width, height):
        return cam
    if not cam.same_aspect(width, height):
        raise BadInputError(f"camera ({cam.source}) is for {cam.width}x{cam.height} images but the image is "
                            f"{width}x{height} (another aspect ratio)")
    return cam.scaled(width, height)


class DepthEstimator:
    """Runs a disparity model; ``estimator(image, camera)`` -> DepthResult.

    Args:
        model: a ``ModelBundle`` (its depth model is used) or an ``OnnxModel`` of kind "disp".
        mirror_average: also run the network on the left-right mirrored image and blend the two
            disparities (``undemon.runtime.mirror.mirror_blend``): twice the network time.
    """

    def __init__(self, model: ModelBundle | OnnxModel, mirror_average: bool = False) -> None:
        self.model = model.disp if isinstance(model, ModelBundle) else model
        if self.model.metadata.kind != "disp":
            raise ModelError(wrong_kind(self.model.path, self.model.metadata.kind, "disp"))
        self.metadata = self.model.metadata
        self.mirror_average = mirror_average

    def network_input(self, image: np.ndarray, order: ChannelOrder = "rgb",
                      name: str | os.PathLike[str] = "image") -> np.ndarray:
        """The network input [1, 3, H_net, W_net] float32 of ``image`` (no model call; thread-safe);
        BadInputError naming ``name`` for an image too small (``undemon.runtime.image.to_network_input``)."""
        meta = self.metadata
        return to_network_input(image, meta.input_height, meta.input_width, order, name=name)

    def run_network(self, x: np.ndarray) -> np.ndarray:
        """Left disparity (fraction of width), (H_net, W_net) float32, of a ``network_input``
        (with ``mirror_average``, blended with the mirrored input's)."""
        own = self.model.run(x, ["disp"])["disp"][0, 0]
        if not self.mirror_average:
            return own
        mirrored = self.model.run(np.ascontiguousarray(x[..., ::-1]), ["disp"])["disp"][0, 0]
        return mirror_blend(own, mirrored[:, ::-1])

    def disparity_fraction(self, image: np.ndarray, order: ChannelOrder = "rgb") -> np.ndarray:
        """Left disparity (fraction of width), (H_net, W_net) float32, at the network size."""
        return self.run_network(self.network_input(image, order))

    def file_disparity_fraction(self, path: str | os.PathLike[str]) -> np.ndarray:
        """``disparity_fraction`` of an image file (BadInputError naming a file it cannot read)."""
        return self.run_network(self.network_input(read_image(path), name=path))

    def result(self, disp_net: np.ndarray, width: int, height: int, camera: Camera | None = None) -> DepthResult:
        """DepthResult at ``width`` x ``height`` (the input image's size) from ``run_network``'s output."""
        cam = camera_for_image(camera, self.metadata.camera, width, height)
        return depth_from_disparity(resize(disp_net, width, height), cam, self.metadata.baseline_m)

    def __call__(self, image: np.ndarray, camera: Camera | None = None, order: ChannelOrder = "rgb") -> DepthResult:
        """Depth of ``image`` (any supported size and dtype, see ``undemon.runtime.image``)."""
        image = np.asarray(image)
        if image.ndim < 2 or image.shape[0] < 1 or image.shape[1] < 1:
            raise BadInputError(f"image must be (H, W[, C]), got shape {image.shape}")
        height, width = image.shape[:2]
        cam = camera_for_image(camera, self.metadata.camera, width, height)
        return self.result(self.disparity_fraction(image, order), width, height, cam)


def depth_from_disparity(disp_fraction: np.ndarray, camera: Camera, baseline_m: float) -> DepthResult:
    """DepthResult from a disparity map (H, W) in fraction of width at the camera's resolution."""
    disparity_px, depth, invalid = disparity_and_depth(disp_fraction, camera.width, camera.fx, baseline_m)
    return DepthResult(disparity_px, depth, camera, float(baseline_m), invalid)


def estimate_depth(image: np.ndarray, camera: Camera | None = None, *, model: ModelBundle | OnnxModel | None = None,
                   order: ChannelOrder = "rgb") -> DepthResult:
    """Metric depth of one image (convenience; build a ``DepthEstimator`` once for many images).

    Args:
        image: RGB/gray/RGBA array, uint8, uint16 or float in [0, 1], any size.
        camera: intrinsics of this image (None: the model's training camera scaled to the image).
        model: bundle or disparity model (None: the bundled default model).
        order: "bgr" for arrays straight from ``cv2.imread``.
    """
    if model is None:
        model = ModelBundle.load(None, need=("disp",))
    return DepthEstimator(model)(image, camera, order)
