"""KITTI calibration files: odometry ``calib.txt``, raw ``calib_cam_to_cam.txt`` and ``calib_velo_to_cam.txt``,
and the per-frame files of stereo 2015 (``calib_cam_to_cam/NNNNNN.txt``, raw's format) and of the 3D
object benchmark (``calib/NNNNNN.txt``: P0..P3, R0_rect, Tr_velo_to_cam, Tr_imu_to_velo).

Conventions (docs/DESIGN.md section 8): P2 is the left colour camera, P3 the right one, both
rectified 3x4 projections in pixels; baseline_m = P3[0,3]/-P3[0,0] - P2[0,3]/-P2[0,0] (metres,
positive when camera 3 is to the right of camera 2). ``Tr`` / velo_to_cam maps velodyne points
(x forward, y left, z up) into camera 0 coordinates (x right, y down, z forward).

Example::

    cam, baseline = camera_from_odometry_calib("seq/calib.txt", 1241, 376)
"""

from __future__ import annotations

import os
import re
from collections.abc import Mapping
from pathlib import Path

import numpy as np

from undemon.atomic import atomic_write_text
from undemon.camera import Camera
from undemon.errors import BadInputError
from undemon.formats._text import check_matrix, format_numbers, parse_key_values

__all__ = [
    "read_odometry_calib", "write_odometry_calib", "read_cam_to_cam", "write_cam_to_cam",
    "read_velo_to_cam", "write_velo_to_cam", "stereo_from_projections",
    "camera_from_odometry_calib", "camera_from_cam_to_cam", "camera_from_calibration", "read_object_calib",
    "find_calibration",
]

_ODOMETRY_KEYS = ("P0", "P1", "P2", "P3", "Tr")
_DEFAULT_TIME = "01-Jan-2000 00:00:00"

PathLike = str | os.PathLike[str]


def _reshape(values: np.ndarray, shape: tuple[int, ...], path: PathLike, key: str) -> np.ndarray:
    if values.size != int(np.prod(shape)):
        raise BadInputError(f"{path}: {key} has {values.size} numbers, expected {int(np.prod(shape))}")
    return values.reshape(shape)


def _odometry_matrices(path: PathLike, required: tuple[str, ...]) -> dict[str, np.ndarray]:
    raw = parse_key_values(path, "calibration")
    if "Tr" not in raw and "Tr_velo_to_cam" in raw:
        raw["Tr"] = raw["Tr_velo_to_cam"]
    missing = [k for k in required if k not in raw]
    if missing:
        raise BadInputError(f"{path}: missing {', '.join(missing)} (not a KITTI odometry calib.txt?)")
    return {k: _reshape(raw[k], (3, 4), path, k) for k in _ODOMETRY_KEYS if k in raw}


def read_odometry_calib(path: PathLike) -> dict[str, np.ndarray]:
    """KITTI odometry ``calib.txt`` -> {"P0".."P3": 3x4, "Tr": 3x4 velodyne -> camera 0} (float64)."""
    return _odometry_matrices(path, _ODOMETRY_KEYS)


def read_object_calib(path: PathLike) -> dict[str, np.ndarray]:
    """3D object benchmark ``calib/NNNNNN.txt`` -> {"P0".."P3": 3x4, "R0_rect": 3x3, "Tr_velo_to_cam": 3x4}.

    A velodyne point X (homogeneous) lands on camera 2's pixel ``P2 @ R0_rect @ Tr_velo_to_cam @ X``
    (R0_rect padded to 4x4). Float64.
    """
    raw = parse_key_values(path, "calibration")
    missing = [k for k in ("P2", "P3", "R0_rect", "Tr_velo_to_cam") if k not in raw]
    if missing:
        raise BadInputError(f"{path}: missing {', '.join(missing)} (not a KITTI object calib/NNNNNN.txt?)")
    out = {k: _reshape(raw[k], (3, 4), path, k) for k in ("P0", "P1", "P2", "P3", "Tr_velo_to_cam") if k in raw}
    out["R0_rect"] = _reshape(raw["R0_rect"], (3, 3), path, "R0_rect")
    return out


def write_odometry_calib(path: PathLike, P0: np.ndarray, P1: np.ndarray, P2: np.ndarray, P3: np.ndarray,
                         Tr: np.ndarray) -> None:
    """Write a KITTI odometry ``calib.txt`` (P0..P3 3x4, Tr 3x4 or 4x4), atomically."""
    lines = []
    for key, value in zip(_ODOMETRY_KEYS, (P0, P1, P2, P3, Tr)):
        arr = np.asarray(value, dtype=np.float64)
        if key == "Tr" and arr.shape == (4, 4):
            arr = arr[:3]
        arr = check_matrix(arr, (3, 4), key, str(path))
        lines.append(f"{key}: {format_numbers(arr)}")
    atomic_write_text(path, "\n".join(lines) + "\n")


def _cam_to_cam_shape(key: str) -> tuple[int, ...] | None:
    prefix = key.rsplit("_", 1)[0]
    return {"K": (3, 3), "R": (3, 3), "R_rect": (3, 3), "T": (3,), "S": (2,), "S_rect": (2,),
            "P_rect": (3, 4)}.get(prefix)


def read_cam_to_cam(path: PathLike) -> dict[str, np.ndarray]:
    """KITTI raw ``calib_cam_to_cam.txt`` -> dict of float64 arrays.

    K_xx, R_xx, R_rect_xx: 3x3; T_xx: [3]; S_xx, S_rect_xx: [2] (width, height in pixels);
    P_rect_xx: 3x4; D_xx and other keys (corner_dist): 1-D as written. ``calib_time`` is ignored.
    P_rect_02 and P_rect_03 must be present.
    """
    raw = parse_key_values(path, "calibration")
    missing = [k for k in ("P_rect_02", "P_rect_03") if k not in raw]
    if missing:
        raise BadInputError(f"{path}: missing {', '.join(missing)} (not a KITTI calib_cam_to_cam.txt?)")
    out: dict[str, np.ndarray] = {}
    for key, values in raw.items():
        shape = _cam_to_cam_shape(key)
        out[key] = _reshape(values, shape, path, key) if shape else values
    return out


def write_cam_to_cam(path: PathLike, calib: Mapping[str, np.ndarray], calib_time: str = _DEFAULT_TIME) -> None:
    """Write ``calib`` (as returned by ``read_cam_to_cam``, in its order) as ``calib_cam_to_cam.txt``."""
    lines = [f"calib_time: {calib_time}"]
    for key, value in calib.items():
        arr = np.asarray(value, dtype=np.float64)
        shape = _cam_to_cam_shape(key)
        if shape is not None:
            arr = check_matrix(arr, shape, key, str(path))
        lines.append(f"{key}: {format_numbers(arr)}")
    atomic_write_text(path, "\n".join(lines) + "\n")


def read_velo_to_cam(path: PathLike) -> np.ndarray:
    """KITTI raw ``calib_velo_to_cam.txt`` (R: 9 numbers, T: 3) -> 4x4 float64 velodyne -> camera 0."""
    raw = parse_key_values(path, "calibration")
    missing = [k for k in ("R", "T") if k not in raw]
    if missing:
        raise BadInputError(f"{path}: missing {', '.join(missing)} (not a KITTI calib_velo_to_cam.txt?)")
    out = np.eye(4)
    out[:3, :3] = _reshape(raw["R"], (3, 3), path, "R")
    out[:3, 3] = _reshape(raw["T"], (3,), path, "T")
    return out


def write_velo_to_cam(path: PathLike, Tr: np.ndarray, calib_time: str = _DEFAULT_TIME) -> None:
    """Write ``calib_velo_to_cam.txt`` from a 4x4 or 3x4 velodyne -> camera 0 transform, atomically."""
    arr = np.asarray(Tr, dtype=np.float64)
    if arr.shape == (4, 4):
        arr = arr[:3]
    arr = check_matrix(arr, (3, 4), "Tr_velo_to_cam", str(path))
    lines = [f"calib_time: {calib_time}", f"R: {format_numbers(arr[:, :3])}", f"T: {format_numbers(arr[:, 3])}",
             "delta_f: 0.000000000000e+00 0.000000000000e+00", "delta_c: 0.000000000000e+00 0.000000000000e+00"]
    atomic_write_text(path, "\n".join(lines) + "\n")


def stereo_from_projections(P2: np.ndarray, P3: np.ndarray,
                            source: str = "") -> tuple[float, float, float, float, float]:
    """(fx, fy, cx, cy, baseline_m) of a rectified pair from its 3x4 projections (pixels, metres)."""
    P2 = check_matrix(P2, (3, 4), "P2", source)
    P3 = check_matrix(P3, (3, 4), "P3", source)
    prefix = f"{source}: " if source else ""
    if P2[0, 0] <= 0 or P2[1, 1] <= 0 or P3[0, 0] <= 0:
        raise BadInputError(f"{prefix}focal length is not positive (P2[0,0]={P2[0, 0]}, P3[0,0]={P3[0, 0]})")
    baseline = P3[0, 3] / -P3[0, 0] - P2[0, 3] / -P2[0, 0]
    return float(P2[0, 0]), float(P2[1, 1]), float(P2[0, 2]), float(P2[1, 2]), float(baseline)


def _camera(P2: np.ndarray, P3: np.ndarray, width: int, height: int, path: PathLike) -> tuple[Camera, float]:
    fx, fy, cx, cy, baseline = stereo_from_projections(P2, P3, str(path))
    if baseline <= 0:
        raise BadInputError(f"{path}: camera 3 is not to the right of camera 2 (baseline {baseline:.4f} m)")
    if int(width) <= 0 or int(height) <= 0:
        raise BadInputError(f"{path}: image size {width}x{height} is not positive")
    return Camera(fx, fy, cx, cy, int(width), int(height), source=str(path)), baseline


def camera_from_odometry_calib(path: PathLike, width: int, height: int) -> tuple[Camera, float]:
    """(left camera from P2, baseline in metres) of an odometry ``calib.txt`` for images ``width`` x ``height``."""
    m = _odometry_matrices(path, ("P2", "P3"))
    return _camera(m["P2"], m["P3"], width, height, path)


def camera_from_cam_to_cam(path: PathLike, width: int | None = None,
                           height: int | None = None) -> tuple[Camera, float]:
    """(left camera from P_rect_02, baseline in metres) of ``calib_cam_to_cam.txt``.

    The image size defaults to S_rect_02; pass ``width``/``height`` to name the size the
    matrices refer to instead (no scaling is applied; use ``Camera.scaled`` for that).
    """
    calib = read_cam_to_cam(path)
    if width is None or height is None:
        if "S_rect_02" not in calib:
            raise BadInputError(f"{path}: missing S_rect_02 (image size); pass width and height")
        w, h = calib["S_rect_02"]
        width = int(round(w)) if width is None else width
        height = int(round(h)) if height is None else height
    return _camera(calib["P_rect_02"], calib["P_rect_03"], width, height, path)


def camera_from_calibration(path: PathLike, width: int, height: int) -> tuple[Camera, float]:
    """(left colour camera, baseline in metres) of any file ``find_calibration`` returns, for
    ``width`` x ``height`` images: a plain folder's ``calib.yaml`` / OpenCV file by its suffix
    (``undemon.formats.stereo_calib``); read as ``calib_cam_to_cam`` when it holds P_rect_02 (raw,
    stereo 2015), else as an odometry / object file (P2, P3)."""
    from undemon.formats.stereo_calib import is_stereo_calibration, read_stereo_calibration

    if is_stereo_calibration(path):
        rig = read_stereo_calibration(path)
        return rig.camera(width, height), rig.baseline_m
    if "P_rect_02" in parse_key_values(path, "calibration"):
        return camera_from_cam_to_cam(path, width, height)
    return camera_from_odometry_calib(path, width, height)


def find_calibration(image_or_seq_path: PathLike) -> Path | None:
    """The calibration file of the left colour camera of a KITTI image or folder, or None.

    Only where the KITTI layouts put it (both matrices read are camera 2's, P2 / P_rect_02):

    * odometry: ``SEQ/calib.txt`` for an image ``SEQ/image_2/x.png``, the folder ``SEQ/image_2``
      or the sequence folder ``SEQ`` (holding ``image_2/``);
    * raw: ``DATE/calib_cam_to_cam.txt`` for an image ``DATE/DRIVE/image_02/data/x.png``, the
      folders ``.../image_02/data`` and ``.../image_02``, or the drive folder ``DATE/DRIVE``
      (holding ``image_02/``);
    * stereo 2015 (one file per frame): ``training/calib_cam_to_cam/000000.txt`` for an image
      ``training/image_2/000000_10.png`` (or ``_11``);
    * 3D object (one file per frame): ``training/calib/000008.txt`` for ``training/image_2/000008.png``;
    * a plain stereo folder: ``DIR/calib.yaml`` (``.yml``, ``.xml``) for ``DIR/left/x.png``, the
      folder ``DIR/left`` or ``DIR`` (holding ``left/``), else the same file one folder up (drives
      ``ROOT/<drive>/left`` sharing ``ROOT/calib.yaml``); for a side-by-side video ``DIR/v.mp4``
      when that file says ``side_by_side: 1``.

    A folder of per-frame layouts has no single calibration (None); each image finds its own.
    Any other place (a ``calib.txt`` next to a loose photo, or folders further up) is not looked at.
    """
    from undemon.formats.stereo_calib import find_stereo_calibration

    p = Path(image_or_seq_path)
    drive = _plain_drive(p)
    if drive is not None:
        return find_stereo_calibration(drive) or find_stereo_calibration(drive.parent)
    if p.is_dir():
        if (p / "image_2").is_dir():
            candidates = [p / "calib.txt"]
        elif (p / "image_02").is_dir():
            candidates = [p.parent / "calib_cam_to_cam.txt"]
        else:
            candidates = _layout_candidates(p / "_")
    else:
        candidates = _layout_candidates(p)
    return next((c for c in candidates if c.is_file()), None)


def _plain_drive(p: Path) -> Path | None:
    """The plain stereo folder (holding ``left/``) of an image ``DIR/left/x.png``, the folder
    ``DIR/left`` or ``DIR`` itself, or of a side-by-side video; None for anything else."""
    if p.is_dir():
        return p if (p / "left").is_dir() else p.parent if p.name == "left" else None
    if p.parent.name == "left":
        return p.parent.parent
    from undemon.formats.sequence import is_video_file
    from undemon.formats.stereo_calib import side_by_side_calibration

    return p.parent if is_video_file(p) and p.is_file() and side_by_side_calibration(p) is not None else None


def _layout_candidates(image: Path) -> list[Path]:
    """The places of the calibration file of an image (or of a folder's child ``_``) in the KITTI layouts."""
    folder = image.parent
    if folder.name == "image_2":  # SEQ/image_2/x.png; per frame: training/image_2/000000_10.png, 000008.png
        frame = re.fullmatch(r"(\d+)(_\d+)?", image.stem)
        per_frame = []
        if frame is not None:
            per_frame = [folder.parent / "calib_cam_to_cam" / f"{frame.group(1)}.txt"] if frame.group(2) else \
                [folder.parent / "calib" / f"{image.stem}.txt"]
        return per_frame + [folder.parent / "calib.txt"]
    if folder.name == "data" and folder.parent.name == "image_02":  # DATE/DRIVE/image_02/data/x.png
        return [folder.parent.parent.parent / "calib_cam_to_cam.txt"]
    if folder.name == "image_02":  # the folder DATE/DRIVE/image_02 given
        return [folder.parent.parent / "calib_cam_to_cam.txt"]
    return []
