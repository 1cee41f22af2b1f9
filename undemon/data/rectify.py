"""Rectify a plain drive's raw frames once, before training (torch-free; OpenCV).

A calibration with OpenCV's ``K1, D1, K2, D2, R, T`` and no ``P1``/``P2`` (``stereoCalibrate``'s
output alone) describes frames as the cameras took them. ``cv2.stereoRectify`` (zero disparity at
infinity, ``alpha=0``: only valid pixels) and ``cv2.initUndistortRectifyMap`` turn each pair into a
rectified one, written once to ``DIR/.undemon-frames/rectified/left|right/`` with a ``calib.yaml``
of the rectified rig (fx, fy, cx, cy of P1, baseline -P2[0,3] / P2[0,0]); the folder is kept while
the calibration file and the frames are unchanged. ``undemon-infer`` on those frames finds that
``calib.yaml``.
"""

from __future__ import annotations

import shutil
from pathlib import Path

import cv2
import numpy as np

from undemon.atomic import atomic_write_text
from undemon.errors import BadInputError
from undemon.formats.image import read_image
from undemon.formats.plain import PlainDrive
from undemon.formats.sequence import list_folder_images
from undemon.formats.stereo_calib import calib_yaml_text, read_stereo_calibration

__all__ = ["RECTIFIED", "rectify_drive"]

#: where a drive's rectified frames go, inside the drive folder (hidden: not a drive itself)
RECTIFIED = Path(".undemon-frames") / "rectified"


def _matrices(path: Path) -> dict[str, np.ndarray]:
    fs = cv2.FileStorage(str(path), cv2.FILE_STORAGE_READ)
    try:
        return {k: np.asarray(fs.getNode(k).mat(), dtype=np.float64) for k in ("K1", "D1", "K2", "D2", "R", "T")}
    finally:
        fs.release()


def _stamp(drive: PlainDrive) -> str:
    files = [drive.calib_path, *drive.left, *drive.right]
    return "\n".join(f"{f.name} {f.stat().st_size} {f.stat().st_mtime_ns}" for f in files) + "\n"


def rectify_drive(drive: PlainDrive, width: int, height: int) -> PlainDrive:
    """The drive with its ``width`` x ``height`` frames rectified (see the module docstring)."""
    out = drive.folder / RECTIFIED
    stamp = _stamp(drive)
    if not ((out / "source.txt").is_file() and (out / "source.txt").read_text() == stamp):
        m = _matrices(drive.calib_path)
        size = (int(width), int(height))
        R1, R2, P1, P2, _, _, _ = cv2.stereoRectify(m["K1"], m["D1"], m["K2"], m["D2"], size, m["R"], m["T"],
                                                    flags=cv2.CALIB_ZERO_DISPARITY, alpha=0)
        if abs(P2[1, 3]) > abs(P2[0, 3]):
            raise BadInputError(f"{drive.calib_path}: T describes a vertical rig; undemon needs the right camera "
                                "beside the left one")
        maps = [cv2.initUndistortRectifyMap(m[f"K{i}"], m[f"D{i}"], Ri, Pi, size, cv2.CV_32FC1)
                for i, Ri, Pi in ((1, R1, P1), (2, R2, P2))]
        shutil.rmtree(out, ignore_errors=True)
        for side in ("left", "right"):
            (out / side).mkdir(parents=True)
        for side, files, (mx, my) in (("left", drive.left, maps[0]), ("right", drive.right, maps[1])):
            for f in files:
                image = cv2.remap(read_image(f), mx, my, cv2.INTER_LINEAR)
                cv2.imwrite(str(out / side / f"{f.stem}.png"),
                            cv2.cvtColor(image, cv2.COLOR_RGB2BGR) if image.ndim == 3 else image)
        baseline = -float(P2[0, 3]) / float(P2[0, 0])
        atomic_write_text(out / "calib.yaml", calib_yaml_text(P1[0, 0], P1[1, 1], P1[0, 2], P1[1, 2], baseline,
                                                             drive.rig.fps))
        atomic_write_text(out / "source.txt", stamp)
    calib = out / "calib.yaml"
    return PlainDrive(out, tuple(list_folder_images(out / "left")), tuple(list_folder_images(out / "right")), calib,
                      read_stereo_calibration(calib))
