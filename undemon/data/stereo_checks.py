"""Checks of a plain stereo folder before any training step (torch-free; OpenCV ORB).

Each problem is one ``BadInputError`` line naming the folder and the fix:

* the left and right frames: the same count, every sampled pair the same size as the first frame;
* rectification: ORB features matched between the left and right frame of a few sampled pairs
  (Lowe's ratio test, disparities within half the width either way, corners refined to sub-pixel
  positions with ``cv2.cornerSubPix``); the median vertical offset
  |y_left - y_right| of the matches must be at most ``MAX_VERTICAL_OFFSET_PX`` (1 px): a pair
  that is not rectified (a right camera rolled by 1 degree: ~2 px at 512 px wide) cannot be
  learned from, however long the training;
* direction: the median disparity x_left - x_right must not be negative (left and right
  swapped, or a baseline of the wrong sign); the baseline's sign and units are checked when the
  calibration is read (``undemon.formats.stereo_calib``);
* the frame rate (a note, not an error): above ``MAX_SNIPPET_HZ`` between snippet frames, the
  motion between frames is small; ``--frame-step`` spaces them (KITTI: 10 Hz).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import cv2
import numpy as np

from undemon.camera import Camera
from undemon.errors import BadInputError
from undemon.formats.image import image_size, read_image
from undemon.preprocess import to_rgb8

if TYPE_CHECKING:
    from undemon.data.plain_layout import PlainDrive

__all__ = ["MAX_VERTICAL_OFFSET_PX", "MAX_SNIPPET_HZ", "PairOffsets", "pair_offsets",
           "check_counts_and_sizes", "check_rectified", "check_drive", "frame_rate_note"]

#: largest accepted median vertical offset between matched features of a left/right pair (pixels)
MAX_VERTICAL_OFFSET_PX = 1.0
#: above this rate between snippet frames, a note suggests --frame-step (KITTI: 10 Hz)
MAX_SNIPPET_HZ = 15.0
_SAMPLED_PAIRS = 5
_MIN_MATCHES = 12


@dataclass(frozen=True)
class PairOffsets:
    """Matched ORB features of one pair: vertical offsets |y_l - y_r| and disparities x_l - x_r (pixels)."""

    dy: np.ndarray
    dx: np.ndarray


def _gray(path: Path) -> np.ndarray:
    return cv2.cvtColor(to_rgb8(read_image(path)), cv2.COLOR_RGB2GRAY)


def pair_offsets(left: np.ndarray, right: np.ndarray) -> PairOffsets:
    """ORB matches of a grey left / right pair (uint8 [H, W]) that pass the ratio test and have a
    disparity of at most half the width either way."""
    orb = cv2.ORB_create(nfeatures=2000, scaleFactor=1.2, nlevels=4, edgeThreshold=15, patchSize=15)
    kl, dl = orb.detectAndCompute(left, None)
    kr, dr = orb.detectAndCompute(right, None)
    if dl is None or dr is None or len(kl) < 2 or len(kr) < 2:
        return PairOffsets(np.zeros(0), np.zeros(0))
    pairs = cv2.BFMatcher(cv2.NORM_HAMMING).knnMatch(dl, dr, k=2)
    good = [p[0] for p in pairs if len(p) == 2 and p[0].distance < 0.75 * p[1].distance]
    if not good:
        return PairOffsets(np.zeros(0), np.zeros(0))
    # ORB's corners sit on whole pixels (of their pyramid level): refined to a tenth of a pixel, a
    # rectified pair's offsets are ~0.1 px and a 1-degree roll's ~1.7 px at 512 px wide (~1.0 at 256)
    crit = (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_COUNT, 20, 0.01)
    pl = cv2.cornerSubPix(left, np.array([kl[m.queryIdx].pt for m in good], np.float32).reshape(-1, 1, 2), (3, 3),
                          (-1, -1), crit).reshape(-1, 2).astype(np.float64)
    pr = cv2.cornerSubPix(right, np.array([kr[m.trainIdx].pt for m in good], np.float32).reshape(-1, 1, 2), (3, 3),
                          (-1, -1), crit).reshape(-1, 2).astype(np.float64)
    dx, dy = pl[:, 0] - pr[:, 0], np.abs(pl[:, 1] - pr[:, 1])
    keep = np.abs(dx) <= left.shape[1] / 2
    return PairOffsets(dy[keep], dx[keep])


def check_counts_and_sizes(drive: PlainDrive) -> tuple[int, int]:
    """(width, height) of the drive's frames; BadInputError when the counts differ or a sampled
    pair's sizes differ from the first left frame's."""
    left, right = drive.left, drive.right
    if len(left) != len(right):
        raise BadInputError(f"{drive.folder}: {len(left)} left frames but {len(right)} right frames: every left "
                            "frame needs its right frame (matched by natural sort of the names)")
    size = image_size(left[0])
    for i in sorted({int(round(v)) for v in np.linspace(0, len(left) - 1, min(len(left), 8))}):
        for path in (left[i], right[i]):
            other = image_size(path)
            if other != size:
                raise BadInputError(f"{path}: {other[0]}x{other[1]}, but {left[0].name} is {size[0]}x{size[1]}: "
                                    "left and right frames must all have one size (resize or crop them alike)")
    return size


def check_rectified(drive: PlainDrive, pairs: int = _SAMPLED_PAIRS) -> tuple[float, float, int]:
    """(median vertical offset px, median disparity px, matches) over ``pairs`` sampled pairs;
    BadInputError when the pairs are not rectified or left and right are swapped."""
    n = len(drive.left)
    dys, dxs = [], []
    for i in sorted({int(round(v)) for v in np.linspace(0, n - 1, min(n, pairs))}):
        m = pair_offsets(_gray(drive.left[i]), _gray(drive.right[i]))
        dys.append(m.dy)
        dxs.append(m.dx)
    dy, dx = np.concatenate(dys), np.concatenate(dxs)
    if dy.size < _MIN_MATCHES:
        raise BadInputError(f"{drive.folder}: only {dy.size} features matched between left and right frames: "
                            "cannot check the rectification (textureless frames, or not a stereo pair?)")
    offset, disparity = float(np.median(dy)), float(np.median(dx))
    if offset > MAX_VERTICAL_OFFSET_PX:
        hint = (f"{Path(drive.rig.source).name} holds K1, D1, K2, D2, R, T: without P1 and P2 in it, undemon-train "
                "rectifies the frames itself (P1/P2 say the frames are rectified already)"
                if drive.rig.has_rectification_inputs else
                "rectify them (OpenCV stereoCalibrate + stereoRectify + initUndistortRectifyMap), or give the "
                "calibration as OpenCV's K1, D1, K2, D2, R, T for undemon-train to rectify them")
        raise BadInputError(f"{drive.folder}: left and right frames are not rectified: matched features are "
                            f"{offset:.1f} px apart vertically (median over {dy.size} matches, at most "
                            f"{MAX_VERTICAL_OFFSET_PX:g} px allowed); {hint}")
    if disparity < -0.5:
        raise BadInputError(f"{drive.folder}: disparities point the wrong way (median x_left - x_right = "
                            f"{disparity:.1f} px): left/ and right/ are swapped")
    return offset, disparity, int(dy.size)


def check_drive(drive: PlainDrive) -> Camera:
    """Every check of one drive; returns its left camera at the frames' size."""
    width, height = check_counts_and_sizes(drive)
    camera = drive.rig.camera(width, height)
    check_rectified(drive)
    return camera


def frame_rate_note(drives: list[PlainDrive], frame_step: int) -> str | None:
    """A note when snippet frames come faster than ``MAX_SNIPPET_HZ`` (from each rig's fps)."""
    fast = [(d, d.rig.fps / frame_step) for d in drives if d.rig.fps is not None
            and d.rig.fps / frame_step > MAX_SNIPPET_HZ]
    if not fast:
        return None
    drive, hz = fast[0]
    step = max(1, int(round(drive.rig.fps / 10.0)))
    return (f"note: {drive.calib_path}: {drive.rig.fps:g} fps with --frame-step {frame_step}: snippet frames "
            f"{hz:g} Hz apart move little between frames (KITTI: 10 Hz); --frame-step {step} gives "
            f"{drive.rig.fps / step:g} Hz")
