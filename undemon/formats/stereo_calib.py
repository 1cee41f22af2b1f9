"""The calibration of a rectified stereo rig beside a plain folder of frames (``calib.yaml``), read
with OpenCV's ``cv2.FileStorage`` (YAML or XML; torch-free).

Two forms are accepted, in pixels of the stored frames and metres:

* undemon's own: ``fx``, ``fy`` (default fx), ``cx``, ``cy``, ``baseline`` (metres, > 0: the right
  camera's distance to the right of the left one), optionally ``fps`` and ``width`` / ``height``
  (the frame size the numbers refer to; default: the frames' size), and ``side_by_side: 1`` for a
  video whose frames hold the left image in their left half and the right one in the other (the
  intrinsics are then those of one half)::

      fx: 718.9
      cx: 607.2
      cy: 185.2
      baseline: 0.54
      fps: 10

* OpenCV's stereo calibration as ``cv2.FileStorage`` writes it after ``stereoCalibrate`` and
  ``stereoRectify``: the rectified projections ``P1``, ``P2`` (camera = P1, baseline =
  -P2[0,3] / P2[0,0]); or ``K1`` and ``T`` (camera = K1, baseline = -T[0]) for frames that are
  already rectified and undistorted. ``image_width`` / ``image_height`` or ``imageSize`` name
  the size; ``T`` is in the calibration target's units (metres expected; millimetres are refused
  with the factor to use). ``K1, D1, K2, D2, R, T`` without ``P1``/``P2`` describe frames that
  still need rectifying (``raw_frames``; ``undemon.data.rectify`` rectifies them before training).

Example::

    calib = read_stereo_calibration("rig/calib.yaml")
    camera = calib.camera(1280, 720)          # undemon.camera.Camera at the frames' size
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from undemon.camera import Camera
from undemon.errors import BadInputError

__all__ = ["CALIB_NAMES", "StereoCalibration", "read_stereo_calibration", "find_stereo_calibration",
           "is_stereo_calibration", "side_by_side_calibration", "calib_yaml_text", "MAX_BASELINE_M"]

#: the file names a plain folder's calibration may have, in order of preference
CALIB_NAMES = ("calib.yaml", "calib.yml", "calib.xml")
#: baselines above this (metres) are taken for another unit (millimetres, centimetres)
MAX_BASELINE_M = 5.0

PathLike = str | os.PathLike[str]


@dataclass(frozen=True)
class StereoCalibration:
    """A rectified rig: left camera intrinsics (pixels at ``size``, or at the frames' size when
    None), baseline (metres), frame rate (Hz, None when not given)."""

    fx: float
    fy: float
    cx: float
    cy: float
    baseline_m: float
    fps: float | None
    size: tuple[int, int] | None
    source: str
    has_rectification_inputs: bool = False
    side_by_side: bool = False
    raw_frames: bool = False  # K1, D1, K2, D2, R, T without P1/P2: the frames still need rectifying

    def camera(self, width: int, height: int) -> Camera:
        """The left camera for ``width`` x ``height`` frames (scaled from ``size`` when that differs;
        BadInputError when the aspect ratio differs or the principal point falls outside)."""
        cam = Camera(self.fx, self.fy, self.cx, self.cy, *(self.size or (int(width), int(height))),
                     source=f"calibration file {self.source}")
        if (cam.width, cam.height) != (int(width), int(height)):
            if abs((cam.width / cam.height) / (int(width) / int(height)) - 1.0) > 0.01:  # 1 %: rounding of a resize
                raise BadInputError(f"{self.source}: calibrated at {cam.width}x{cam.height}, but the frames are "
                                    f"{width}x{height} (another aspect ratio: crop or recalibrate)")
            cam = cam.scaled(int(width), int(height))
        if not (0 <= cam.cx <= cam.width and 0 <= cam.cy <= cam.height):
            raise BadInputError(f"{self.source}: principal point ({cam.cx:.1f}, {cam.cy:.1f}) lies outside the "
                                f"{cam.width}x{cam.height} frames: the calibration does not fit them")
        return Camera(cam.fx, cam.fy, cam.cx, cam.cy, cam.width, cam.height, source=f"calibration file {self.source}")


def calib_yaml_text(fx: float, fy: float, cx: float, cy: float, baseline_m: float, fps: float | None) -> str:
    """``calib.yaml`` in undemon's own form (``fps`` None: left out), readable by ``cv2.FileStorage``."""
    text = (f"# rectified stereo rig: pixels of the stored frames, baseline in metres\n"
            f"fx: {fx:.6f}\nfy: {fy:.6f}\ncx: {cx:.6f}\ncy: {cy:.6f}\nbaseline: {baseline_m:.6f}\n")
    return text + (f"fps: {fps:g}\n" if fps is not None else "")


def is_stereo_calibration(path: PathLike) -> bool:
    """Whether ``path`` is named like a plain folder's calibration (``CALIB_NAMES``' suffixes)."""
    return Path(path).suffix.lower() in (".yaml", ".yml", ".xml")


def find_stereo_calibration(folder: PathLike) -> Path | None:
    """``folder/calib.yaml`` (or ``.yml`` / ``.xml``) when present, else None."""
    return next((Path(folder) / n for n in CALIB_NAMES if (Path(folder) / n).is_file()), None)


def _open(path: Path):  # noqa: ANN202
    import cv2

    if not path.is_file():
        raise BadInputError(f"{path}: calibration file not found")
    try:
        fs = cv2.FileStorage(str(path), cv2.FILE_STORAGE_READ)
    except (cv2.error, SystemError) as exc:  # a parse error: cv2.error, or SystemError around it
        cause = exc.__cause__ or exc.__context__ or exc
        message = " ".join(str(cause).split())[-160:]
        raise BadInputError(f"{path}: not a YAML/XML calibration OpenCV can read ({message})") from None
    if not fs.isOpened():
        raise BadInputError(f"{path}: not a YAML/XML calibration OpenCV can read")
    return fs


def _node(fs, path: Path, key: str, shape: tuple[int, ...] | None = None) -> np.ndarray | float | None:  # noqa: ANN001
    """A number (shape None) or a matrix of ``shape`` from ``fs``, None when absent."""
    node = fs.getNode(key)
    if node.empty() or node.isNone():
        return None
    if shape is None:
        if node.isSeq() and key == "imageSize":  # [w, h]
            return np.array([node.at(i).real() for i in range(node.size())], dtype=np.float64)
        if not (node.isReal() or node.isInt()):
            raise BadInputError(f"{path}: {key} is not a number")
        value = float(node.real())
    else:
        mat = node.mat()
        if mat is None:
            if node.isSeq():
                mat = np.array([node.at(i).real() for i in range(node.size())], dtype=np.float64)
            else:
                raise BadInputError(f"{path}: {key} is not a matrix")
        mat = np.asarray(mat, dtype=np.float64)
        if mat.size != int(np.prod(shape)):
            raise BadInputError(f"{path}: {key} has {mat.size} numbers, expected {int(np.prod(shape))}")
        value = mat.reshape(shape)
        if not np.all(np.isfinite(value)):
            raise BadInputError(f"{path}: {key} holds a non-finite number")
        return value
    if not math.isfinite(value):
        raise BadInputError(f"{path}: {key} is not a finite number")
    return value


def _size(fs, path: Path) -> tuple[int, int] | None:  # noqa: ANN001
    for wk, hk in (("width", "height"), ("image_width", "image_height")):
        w, h = _node(fs, path, wk), _node(fs, path, hk)
        if w is not None and h is not None:
            return int(w), int(h)
    size = _node(fs, path, "imageSize")
    if size is not None:
        arr = np.asarray(size, dtype=np.float64).ravel()
        if arr.size == 2:
            return int(arr[0]), int(arr[1])
    return None


def _check_baseline(baseline: float, path: Path, where: str) -> float:
    if not baseline > 0:
        raise BadInputError(f"{path}: baseline {baseline:g} ({where}) is not positive: the right camera must sit "
                            "to the right of the left one (left and right swapped?)")
    if baseline > MAX_BASELINE_M:
        factor = 1000.0 if baseline >= 20.0 else 100.0  # 120: 0.12 m in millimetres; 12: in centimetres
        unit = "millimetres" if factor == 1000.0 else "centimetres"
        raise BadInputError(f"{path}: baseline {baseline:g} ({where}) looks like {unit}, not metres: give "
                            f"{baseline / factor:g} (metres)")
    return float(baseline)


def read_stereo_calibration(path: PathLike) -> StereoCalibration:
    """The rig of ``calib.yaml`` / an OpenCV stereo calibration (see the module docstring).

    Raises BadInputError naming the file: unreadable, no camera in it, a vertical or skewed
    rectification, a baseline that is not positive or not in metres, a focal length that is not
    positive, a frame rate that is not positive.
    """
    p = Path(path)
    fs = _open(p)
    try:
        fx = _node(fs, p, "fx")
        P1, P2 = _node(fs, p, "P1", (3, 4)), _node(fs, p, "P2", (3, 4))
        K1, T = _node(fs, p, "K1", (3, 3)), _node(fs, p, "T", (3,))
        raw_model = all(not fs.getNode(k).empty() for k in ("K1", "D1", "K2", "D2", "R", "T"))
        raw_frames = raw_model and fx is None and (P1 is None or P2 is None)
        if fx is not None:
            fy = _node(fs, p, "fy")
            cx, cy, baseline = _node(fs, p, "cx"), _node(fs, p, "cy"), _node(fs, p, "baseline")
            missing = [k for k, v in (("cx", cx), ("cy", cy), ("baseline", baseline)) if v is None]
            if missing:
                raise BadInputError(f"{p}: missing {', '.join(missing)} (calib.yaml needs fx, cx, cy and baseline "
                                    "in metres; fy and fps are optional)")
            fy = fx if fy is None else fy
            baseline = _check_baseline(float(baseline), p, "baseline")
        elif P1 is not None and P2 is not None:
            if abs(P2[1, 3]) > abs(P2[0, 3]):
                raise BadInputError(f"{p}: P2 describes a vertical rig (P2[1,3] = {P2[1, 3]:g}); undemon needs the "
                                    "right camera beside the left one")
            if abs(P1[0, 2] - P2[0, 2]) > 0.5:
                raise BadInputError(f"{p}: P1 and P2 have different cx ({P1[0, 2]:g}, {P2[0, 2]:g}): disparities "
                                    "would carry that offset; rectify with flags=cv2.CALIB_ZERO_DISPARITY")
            fx, fy, cx, cy = float(P1[0, 0]), float(P1[1, 1]), float(P1[0, 2]), float(P1[1, 2])
            baseline = _check_baseline(-float(P2[0, 3]) / float(P2[0, 0]), p, "-P2[0,3]/P2[0,0]")
        elif K1 is not None and T is not None:
            fx, fy, cx, cy = float(K1[0, 0]), float(K1[1, 1]), float(K1[0, 2]), float(K1[1, 2])
            baseline = _check_baseline(-float(T[0]), p, "-T[0]")
        else:
            raise BadInputError(f"{p}: no camera found: expected fx, cx, cy, baseline (calib.yaml), or OpenCV's "
                                "P1 and P2 (stereoRectify), or K1 and T")
        fps = _node(fs, p, "fps")
        size = _size(fs, p)
        side_by_side = _node(fs, p, "side_by_side")
    finally:
        fs.release()
    if not (fx > 0 and fy > 0):
        raise BadInputError(f"{p}: focal lengths must be > 0 pixels (fx={fx:g}, fy={fy:g})")
    if fps is not None and not fps > 0:
        raise BadInputError(f"{p}: fps {fps:g} is not positive")
    if size is not None and not (size[0] > 0 and size[1] > 0):
        raise BadInputError(f"{p}: image size {size[0]}x{size[1]} is not positive")
    return StereoCalibration(float(fx), float(fy), float(cx), float(cy), float(baseline),
                             None if fps is None else float(fps), size, str(p), raw_model, bool(side_by_side),
                             raw_frames)


def side_by_side_calibration(video: PathLike) -> StereoCalibration | None:
    """The calibration beside ``video`` when it says ``side_by_side: 1``, else None."""
    calib = find_stereo_calibration(Path(video).parent)
    if calib is None:
        return None
    rig = read_stereo_calibration(calib)
    return rig if rig.side_by_side else None
