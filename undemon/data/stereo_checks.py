"""Checks of a plain stereo folder before any training step (torch-free; OpenCV ORB).

Each problem is one ``BadInputError`` line naming the folder and the fix:

* the left and right frames: the same count, every sampled pair the same size as the first frame;
* rectification: ORB features matched between the left and right frame of a few sampled pairs
  (Lowe's ratio test, disparities within half the width either way, corners refined to sub-pixel
  positions with ``cv2.cornerSubPix``). Their vertical offsets dy = y_left - y_right are fitted as
  a shift plus a slope across the image, dy = shift + slope * (x - cx) with cx the image's centre
  (least squares after outlier cuts at 3 scaled median absolute deviations): a roll of the right
  camera about the centre moves the points on one side up and those on the other down, which a
  median would not see. The pair is refused when the shift is over ``MAX_VERTICAL_OFFSET_PX``
  (1 px) or the slope moves the image's edges over it (|slope| * width / 2 > 1 px: a roll of
  1 degree at any width of 115 px or more), naming the shift in pixels and the roll in degrees
  (atan(slope)): the photometric loss cannot learn from such a pair, however long the training;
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
    from undemon.formats.plain import PlainDrive

__all__ = ["MAX_VERTICAL_OFFSET_PX", "MAX_SNIPPET_HZ", "PairOffsets", "pair_offsets", "VerticalFit",
           "fit_vertical_offsets", "Rectification", "check_counts_and_sizes", "check_rectified", "check_drive",
           "frame_rate_note"]

#: largest accepted vertical offset between a left/right pair's matched features (pixels): of the
#: fitted shift, and of the fitted slope at the image's left and right edges
MAX_VERTICAL_OFFSET_PX = 1.0
#: above this rate between snippet frames, a note suggests --frame-step (KITTI: 10 Hz)
MAX_SNIPPET_HZ = 15.0
_SAMPLED_PAIRS = 5
_MIN_MATCHES = 12
#: outlier cut of the vertical fit: residuals over this many scaled MADs (at least _MIN_CUT_PX) go
_CUT_MADS = 3.0
_MIN_CUT_PX = 0.1
_FIT_ROUNDS = 5
#: a refined corner moved by more than this from ORB's position (pixels)
_REFINED_PX = 1e-4


@dataclass(frozen=True)
class PairOffsets:
    """Matched ORB features of one pair (pixels): the left feature's x from the image's centre
    (x - (width - 1) / 2), the vertical offset y_l - y_r and the disparity x_l - x_r; ``width`` of the pair."""

    u: np.ndarray
    dy: np.ndarray
    dx: np.ndarray
    width: int


@dataclass(frozen=True)
class VerticalFit:
    """dy = shift_px + slope * u (u: x from the image's centre, pixels), fitted on ``inliers`` matches."""

    shift_px: float
    slope: float
    inliers: int

    @property
    def roll_deg(self) -> float:
        """The roll of the right frame against the left that the slope amounts to (degrees, atan(slope))."""
        return float(np.degrees(np.arctan(self.slope)))

    def edge_offset_px(self, width: int) -> float:
        """Vertical offset from the slope alone at the left and right edges of a frame ``width`` px wide."""
        return abs(self.slope) * width / 2.0


@dataclass(frozen=True)
class Rectification:
    """What ``check_rectified`` measured: the vertical fit, the frames' width (px), the median disparity (px)
    and the number of matches."""

    fit: VerticalFit
    width: int
    disparity_px: float
    matches: int

    @property
    def edge_offset_px(self) -> float:
        """Vertical offset from the fitted roll at the image's edges (pixels)."""
        return self.fit.edge_offset_px(self.width)


def _gray(path: Path) -> np.ndarray:
    return cv2.cvtColor(to_rgb8(read_image(path)), cv2.COLOR_RGB2GRAY)


def pair_offsets(left: np.ndarray, right: np.ndarray) -> PairOffsets:
    """ORB matches of a grey left / right pair (uint8 [H, W]) that pass the ratio test, have a
    disparity of at most half the width either way and a corner refined to sub-pixel in both frames."""
    width = int(left.shape[1])
    none = PairOffsets(np.zeros(0), np.zeros(0), np.zeros(0), width)
    orb = cv2.ORB_create(nfeatures=2000, scaleFactor=1.2, nlevels=4, edgeThreshold=15, patchSize=15)
    kl, dl = orb.detectAndCompute(left, None)
    kr, dr = orb.detectAndCompute(right, None)
    if dl is None or dr is None or len(kl) < 2 or len(kr) < 2:
        return none
    pairs = cv2.BFMatcher(cv2.NORM_HAMMING).knnMatch(dl, dr, k=2)
    good = [p[0] for p in pairs if len(p) == 2 and p[0].distance < 0.75 * p[1].distance]
    if not good:
        return none
    # ORB's corners sit on whole pixels (of their pyramid level): refined to a tenth of a pixel, a
    # rectified pair's offsets are ~0.1 px, while a 1-degree roll moves the edges by W/2 * tan(1 deg).
    # A corner that cornerSubPix leaves where ORB put it (no corner in its window) has no sub-pixel
    # position: its offset would read 0 whatever the pair, pulling the fitted roll toward none
    crit = (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_COUNT, 20, 0.01)
    ol = np.array([kl[m.queryIdx].pt for m in good], np.float32).reshape(-1, 1, 2)
    orr = np.array([kr[m.trainIdx].pt for m in good], np.float32).reshape(-1, 1, 2)
    pl = cv2.cornerSubPix(left, ol.copy(), (3, 3), (-1, -1), crit).reshape(-1, 2).astype(np.float64)
    pr = cv2.cornerSubPix(right, orr.copy(), (3, 3), (-1, -1), crit).reshape(-1, 2).astype(np.float64)
    refined = ((np.abs(pl - ol.reshape(-1, 2)).max(axis=1) > _REFINED_PX)
               & (np.abs(pr - orr.reshape(-1, 2)).max(axis=1) > _REFINED_PX))
    dx, dy = pl[:, 0] - pr[:, 0], pl[:, 1] - pr[:, 1]
    keep = refined & (np.abs(dx) <= width / 2)
    return PairOffsets(pl[keep, 0] - (width - 1) / 2.0, dy[keep], dx[keep], width)


def fit_vertical_offsets(u: np.ndarray, dy: np.ndarray) -> VerticalFit:
    """Robust fit of dy = shift + slope * u (pixels; u the x from the image's centre): the matches
    within 3 scaled MADs of the median dy, then least squares, cutting those whose residual is over
    3 scaled MADs (at least 0.1 px) and fitting again until no match changes side."""
    u, dy = np.asarray(u, np.float64), np.asarray(dy, np.float64)

    def within(r: np.ndarray) -> np.ndarray:
        centre = np.median(r)
        return np.abs(r - centre) <= max(_CUT_MADS * 1.4826 * float(np.median(np.abs(r - centre))), _MIN_CUT_PX)

    keep = within(dy)
    shift, slope = float(np.median(dy)), 0.0
    for _ in range(_FIT_ROUNDS):
        if keep.sum() < 2 or np.ptp(u[keep]) == 0:
            break
        slope, shift = (float(v) for v in np.polyfit(u[keep], dy[keep], 1))
        now = within(dy - (shift + slope * u))
        if np.array_equal(now, keep):
            break
        keep = now
    return VerticalFit(shift, slope, int(keep.sum()))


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


def check_rectified(drive: PlainDrive, pairs: int = _SAMPLED_PAIRS) -> Rectification:
    """The vertical fit, width, median disparity and matches over ``pairs`` sampled pairs;
    BadInputError when the pairs are not rectified (a shift over ``MAX_VERTICAL_OFFSET_PX``, or a
    roll that moves the image's edges by more) or left and right are swapped."""
    n = len(drive.left)
    found = [pair_offsets(_gray(drive.left[i]), _gray(drive.right[i]))
             for i in sorted({int(round(v)) for v in np.linspace(0, n - 1, min(n, pairs))})]
    u, dy, dx = (np.concatenate([getattr(m, k) for m in found]) for k in ("u", "dy", "dx"))
    if dy.size < _MIN_MATCHES:
        raise BadInputError(f"{drive.folder}: only {dy.size} features matched between left and right frames: "
                            "cannot check the rectification (textureless frames, or not a stereo pair?)")
    fit = fit_vertical_offsets(u, dy)
    if fit.inliers < _MIN_MATCHES:
        raise BadInputError(f"{drive.folder}: only {fit.inliers} of {dy.size} matched features agree on one vertical "
                            "offset: cannot check the rectification (repetitive texture, or not a stereo pair?)")
    result = Rectification(fit, found[0].width, float(np.median(dx)), int(dy.size))
    problems = []
    if abs(fit.shift_px) > MAX_VERTICAL_OFFSET_PX:
        problems.append(f"matched features are {abs(fit.shift_px):.1f} px apart vertically at the image's centre")
    if result.edge_offset_px > MAX_VERTICAL_OFFSET_PX:
        problems.append(f"the right frame is rolled by {abs(fit.roll_deg):.2f} degrees against the left "
                        f"({result.edge_offset_px:.1f} px apart vertically at the edges of {result.width} px)")
    if problems:
        hint = (f"{Path(drive.rig.source).name} holds K1, D1, K2, D2, R, T: without P1 and P2 in it, undemon-train "
                "rectifies the frames itself (P1/P2 say the frames are rectified already)"
                if drive.rig.has_rectification_inputs else
                "rectify them (OpenCV stereoCalibrate + stereoRectify + initUndistortRectifyMap), or give the "
                "calibration as OpenCV's K1, D1, K2, D2, R, T for undemon-train to rectify them")
        raise BadInputError(f"{drive.folder}: left and right frames are not rectified: {' and '.join(problems)} "
                            f"(fit over {fit.inliers} of {dy.size} matches, at most {MAX_VERTICAL_OFFSET_PX:g} px "
                            f"allowed); {hint}")
    if result.disparity_px < -0.5:
        raise BadInputError(f"{drive.folder}: disparities point the wrong way (median x_left - x_right = "
                            f"{result.disparity_px:.1f} px): left/ and right/ are swapped")
    return result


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
