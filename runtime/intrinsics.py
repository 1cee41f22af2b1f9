"""Which camera intrinsics a run uses, in order of preference:

1. the flags ``--fx --fy --cx --cy`` (pixels of the input image; fy defaults to fx, cx / cy to the
   image centre): what the user says wins;
2. a KITTI calibration file where the KITTI layouts put it (``SEQ/calib.txt`` for
   ``SEQ/image_2/*.png``, ``DATE/calib_cam_to_cam.txt`` for ``DATE/DRIVE/image_02/data/*.png``, and
   per frame ``training/calib_cam_to_cam/000000.txt`` for stereo 2015's ``training/image_2/000000_10.png``
   and ``training/calib/000008.txt`` for the object benchmark's ``training/image_2/000008.png``;
   ``undemon.formats.find_calibration``), taken to be at the input image's resolution;
3. the model's training camera fitted to the image (``Camera.fitted``: fx scaled by the width,
   square pixels, fy = fx, at every aspect ratio).

An input that records its own camera (a ROS 2 bag's ``CameraInfo``, ``undemon.runtime.bag``) puts
it between the flags and the calibration file: flags > recorded camera > calibration file >
training camera.

``Camera.source`` records the choice so that the run can print it.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

from undemon.camera import Camera
from undemon.errors import BadInputError

__all__ = ["CameraFlags", "InputCamera", "flag_name", "resolve_camera", "calibration_camera", "check_calibration",
           "default_camera", "implausible", "camera_warning", "camera_log_lines", "PLAUSIBLE_FOV_DEG",
           "PLAUSIBLE_PIXEL_ASPECT", "recorded_camera"]


def flag_name(key: str) -> str:
    """How the command line names an intrinsic in its messages: ``fx`` -> ``--fx``."""
    return f"--{key}"


@dataclass(frozen=True)
class CameraFlags:
    """Intrinsics given on the command line (pixels at the input resolution); None = not given.

    Checked where they enter, once (BadInputError): fy/cx/cy without fx, a value that is not a
    finite number, a focal length that is not positive. ``name`` says how messages name each
    field (``flag_name``: ``--fx``; a request's fields: ``fx``).
    """

    fx: float | None = None
    fy: float | None = None
    cx: float | None = None
    cy: float | None = None
    name: Callable[[str], str] = field(default=flag_name, compare=False, repr=False)

    def __post_init__(self) -> None:
        name = self.name
        if self.given and self.fx is None:
            raise BadInputError(f"{name('fy')}/{name('cx')}/{name('cy')} need {name('fx')}")
        for key in ("fx", "fy", "cx", "cy"):
            value = getattr(self, key)
            if value is None:
                continue
            if not math.isfinite(float(value)):
                raise BadInputError(f"{name(key)} must be a finite number of pixels (got {value})")
            if key in ("fx", "fy") and not float(value) > 0:
                raise BadInputError(f"{name(key)} must be > 0 pixels (got {value})")

    @property
    def given(self) -> bool:
        """Whether any flag was given."""
        return any(v is not None for v in (self.fx, self.fy, self.cx, self.cy))

    def camera(self, width: int, height: int, where: object = None) -> Camera:
        """The camera these flags describe for a ``width`` x ``height`` image (``where``: the image,
        named in the message when given); fy defaults to fx, cx / cy to the image centre.

        Raises BadInputError when no fx was given, or for a principal point outside the image.
        """
        if self.fx is None:
            raise BadInputError(f"no {self.name('fx')} given")
        fx = float(self.fx)
        fy = float(self.fy) if self.fy is not None else fx
        cx = float(self.cx) if self.cx is not None else (width - 1) / 2.0  # the image centre (undemon.camera)
        cy = float(self.cy) if self.cy is not None else (height - 1) / 2.0
        if not (0 <= cx <= width and 0 <= cy <= height):
            prefix = f"{where}: " if where is not None else ""
            raise BadInputError(f"{prefix}principal point ({cx}, {cy}) lies outside the {width}x{height} image "
                                f"({self.name('cx')}/{self.name('cy')}: pixels of the input image)")
        return Camera(fx, fy, cx, cy, int(width), int(height), source="flags --fx/--fy/--cx/--cy")


@dataclass(frozen=True)
class InputCamera:
    """The camera of one input (an image, a video, a sequence), decided once per input in the
    order above: the flags, else ``recorded``, else ``calibration``, else the ``training`` camera
    fitted to the image.

    ``calibration`` is searched even when the flags win: the camera line names the file (or the
    ``recorded`` camera) they win over. ``recorded``: the camera the input carries (a bag's
    ``CameraInfo``; its ``source`` names the bag and the topic), None for files without one.
    ``at(width, height)`` gives the camera at an image's size (pixels).
    """

    where: Path | None
    flags: CameraFlags | None
    calibration: Path | None
    training: Camera
    recorded: Camera | None = None

    @classmethod
    def find(cls, input_path: str | Path | None, flags: CameraFlags | None, training: Camera) -> InputCamera:
        """The rule for ``input_path`` (its calibration file looked for where the KITTI layouts or a
        plain stereo folder put it, ``undemon.formats.find_calibration``; None: no search)."""
        from undemon.formats.calib import find_calibration

        where = None if input_path is None else Path(input_path)
        calib = find_calibration(where) if where is not None else None
        return cls(where, flags, None if calib is None else Path(calib), training)

    @property
    def flags_given(self) -> bool:
        """Whether the flags decide (a camera error is then the flags' fault, not the input's)."""
        return self.flags is not None and self.flags.given

    def at(self, width: int, height: int) -> Camera:
        """The camera for a ``width`` x ``height`` image of this input (BadInputError naming the
        input or the calibration file when it does not fit)."""
        calib, recorded = self.calibration, self.recorded
        if self.flags is not None and self.flags.given:
            cam = self.flags.camera(width, height, self.where)
            if calib is None and recorded is None:
                return cam
            over = recorded.source if recorded is not None else f"the calibration file {calib}"
            return Camera(cam.fx, cam.fy, cam.cx, cam.cy, cam.width, cam.height,
                          source=f"{cam.source} (they win over {over})")
        if recorded is not None:
            return recorded_camera(recorded, int(width), int(height))
        if calib is not None:
            return calibration_camera(calib.resolve(), int(width), int(height))
        return default_camera(self.training, int(width), int(height))


#: horizontal fields of view (degrees) outside which a camera is reported as implausible
PLAUSIBLE_FOV_DEG = (1.0, 160.0)
#: pixel aspect ratios fy / fx outside which a camera is reported as implausible
PLAUSIBLE_PIXEL_ASPECT = (0.5, 2.0)


def implausible(camera: Camera) -> str | None:
    """Why ``camera`` is unlikely to be a real camera's for its image size (a horizontal field of
    view outside ``PLAUSIBLE_FOV_DEG``, pixels far from square), or None when it looks real."""
    fov = math.degrees(2.0 * math.atan(camera.width / (2.0 * camera.fx)))
    aspect = camera.fy / camera.fx
    problems = []
    if not PLAUSIBLE_FOV_DEG[0] <= fov <= PLAUSIBLE_FOV_DEG[1]:
        problems.append(f"fx={camera.fx:g} px gives a {fov:.3g} degree horizontal field of view over "
                        f"{camera.width} px (expected {PLAUSIBLE_FOV_DEG[0]:g}-{PLAUSIBLE_FOV_DEG[1]:g})")
    if not PLAUSIBLE_PIXEL_ASPECT[0] <= aspect <= PLAUSIBLE_PIXEL_ASPECT[1]:
        problems.append(f"fy/fx = {aspect:.3g} (pixels are nearly square on real cameras)")
    if not problems:
        return None
    return "; ".join(problems) + "; depth scales with fx: check the intrinsics"


def camera_warning(camera: Camera) -> str | None:
    """``implausible camera: WHY`` for an implausible ``camera`` (``implausible``), else None: what
    ``undemon-infer`` prints after ``warning:`` and ``undemon-serve`` answers and logs."""
    why = implausible(camera)
    return None if why is None else f"implausible camera: {why}"


def camera_log_lines(camera: Camera) -> list[str]:
    """The lines a run prints for the camera it uses: ``camera: SOURCE (fx=...)`` and, for an
    implausible one, a ``warning:`` line (``camera_warning``)."""
    lines = [f"camera: {camera.source} (fx={camera.fx:.2f} fy={camera.fy:.2f} cx={camera.cx:.2f} "
             f"cy={camera.cy:.2f} px at {camera.width}x{camera.height})"]
    warning = camera_warning(camera)
    if warning is not None:
        lines.append(f"warning: {warning}")
    return lines


@functools.lru_cache(maxsize=64)
def calibration_camera(calib: Path, width: int, height: int) -> Camera:
    """Left colour camera (P2 / P_rect_02) of a KITTI calibration file, for a ``width`` x ``height`` image."""
    from undemon.formats.calib import camera_from_calibration

    camera, _ = camera_from_calibration(calib, width, height)
    if not (0 <= camera.cx <= width and 0 <= camera.cy <= height):
        raise BadInputError(f"{calib}: principal point ({camera.cx:.1f}, {camera.cy:.1f}) lies outside the "
                            f"{width}x{height} image: the calibration does not fit these images")
    return Camera(camera.fx, camera.fy, camera.cx, camera.cy, width, height, source=f"calibration file {calib}")


def recorded_camera(camera: Camera, width: int, height: int) -> Camera:
    """An input's recorded ``camera`` for a ``width`` x ``height`` image of it: as recorded, or
    scaled when it was recorded for another size of the same aspect ratio (within 1%).

    Raises BadInputError naming ``camera.source`` for another aspect ratio or a principal point
    outside the image.
    """
    cam = camera
    if (cam.width, cam.height) != (width, height):
        if not cam.same_aspect(width, height):
            raise BadInputError(f"{cam.source}: is for {cam.width}x{cam.height} images but the image is "
                                f"{width}x{height} (another aspect ratio)")
        cam = cam.scaled(width, height)
    if not (0 <= cam.cx <= width and 0 <= cam.cy <= height):
        raise BadInputError(f"{cam.source}: principal point ({cam.cx:.1f}, {cam.cy:.1f}) lies outside the "
                            f"{width}x{height} image")
    return cam


def check_calibration(input_path: str | Path, width: int, height: int) -> None:
    """Parse the calibration file that ``resolve_camera`` would take for ``input_path`` (if any) for
    a ``width`` x ``height`` image: BadInputError naming it when it is unparseable or does not fit.
    For runs that take no intrinsics (odometry without depth) but must not ignore a broken file."""
    from undemon.formats.calib import find_calibration

    calib = find_calibration(input_path)
    if calib is not None:
        calibration_camera(Path(calib).resolve(), int(width), int(height))


def resolve_camera(input_path: str | Path | None, width: int, height: int, flags: CameraFlags | None,
                   fallback: Camera) -> Camera:
    """The camera for an image of ``width`` x ``height`` read from ``input_path`` (``InputCamera``).

    Args:
        input_path: the image, video or sequence folder (calibration files are searched where the
            KITTI layouts put them); None skips the search.
        flags: command-line intrinsics, or None.
        fallback: the model's training camera (any resolution; scaled to the image).
    """
    return InputCamera.find(input_path, flags, fallback).at(width, height)


def default_camera(training: Camera, width: int, height: int) -> Camera:
    """The model's training camera for a ``width`` x ``height`` image (``Camera.fitted``), its source
    saying how it was fitted (fx scaled by the width, square pixels)."""
    cam = training.fitted(width, height)
    how = f"model training camera scaled to {width}x{height}"
    if not training.same_aspect(width, height):
        how += (f" (aspect ratio {width / height:.2f}, trained at {training.width / training.height:.2f}: "
                "fx scaled by the width, square pixels: fy = fx)")
    elif abs(training.fy - training.fx) > 1e-6 * training.fx:
        how += " (square pixels: fy = fx)"
    return Camera(cam.fx, cam.fy, cam.cx, cam.cy, cam.width, cam.height, source=how)
