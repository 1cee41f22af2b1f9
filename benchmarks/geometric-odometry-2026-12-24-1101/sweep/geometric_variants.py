"""An earlier state of runtime/geometric.py (2026-12-24), kept with the variants sweep.py measured: the rotation
from the essential matrix, the translation from near points only, depth-edge filtering. Not the product path.

Geometric odometry: each step from tracked corners, the depth network's metric depth and PnP.

For each pair of consecutive frames (t, t+1): Shi-Tomasi corners of frame t tracked into frame
t+1 by pyramidal Lucas-Kanade, kept where the backward track returns within ``fb_max_px``;
each corner lifted to 3D with frame t's metric depth (the depth network's disparity, converted
by ``undemon.disparity``; points beyond ``max_depth_m`` are left out, since the far field's
depth is the least sure); the step T_{t->t+1} from ``cv2.solvePnPRansac`` refined on its inliers
(``cv2.solvePnPRefineLM``). The scale is the depth's alone (metres), nothing is fitted.

Where the geometry cannot measure a step (too few tracked corners with a depth, or too few
inliers: textureless or blurred frames) the pose network's step is used instead (counted in
``GeometricOdometry.counts``). The pose network runs only for those steps, on the latest window
of frames that holds both frames of the step. Conventions as ``undemon.runtime.odometry``:
T_{t->s} maps camera-t points into camera s; C_{t+1} = C_t @ inv(T_{t->t+1}), C_0 = I.
"""

from __future__ import annotations

from collections import Counter, deque
from dataclasses import dataclass
from typing import Any

import cv2
import numpy as np

from undemon.camera import Camera
from undemon.disparity import depth_from_disparity_fraction
from undemon.errors import BadInputError, ModelError
from undemon.preprocess import to_rgb8
from undemon.runtime.odometry import PoseSource, check_frame_count, check_frame_size
from undemon.runtime.transforms import invert_transform
from undemon.snippet import source_indices

__all__ = ["GeometricSettings", "GeometricOdometry", "StepResult", "grey8", "track_corners", "solve_step",
           "sample_depth", "FALLBACK_REASONS"]

FALLBACK_REASONS = {"corners": "too few tracked corners with a depth", "inliers": "too few PnP inliers"}


@dataclass(frozen=True)
class GeometricSettings:
    """The geometry's settings (pixels are those of the tracking image, see ``track_width_px``)."""

    max_corners: int = 400
    corner_quality: float = 0.005
    min_distance_px: float = 4.0
    lk_window_px: int = 15
    lk_levels: int = 3
    fb_max_px: float = 0.5
    track_width_px: int = 640      # wider frames are tracked downscaled by a whole factor to about this
    min_depth_m: float = 0.5
    max_depth_m: float = 40.0
    ransac_px: float = 1.0
    min_inliers: int = 30
    translation_max_depth_m: float = 0.0  # > 0: the translation again from the inliers nearer than this, R kept
    rotation: str = "pnp"                  # or "essential": R from the essential matrix of all tracks
    edge_ratio: float = 0.0                # > 0: corners whose disparity varies more (max / min, 3 x 3) are left out
    edge_window: int = 3


@dataclass(frozen=True)
class StepResult:
    """One step: T [4, 4] T_{t->t+1} (None: not measured), inliers, and the reason when None."""

    T: np.ndarray | None
    inliers: int
    reason: str = ""


def grey8(frame: np.ndarray) -> np.ndarray:
    """(H, W) uint8 grey of any supported frame (grey kept as it is; colour by ``cv2.COLOR_RGB2GRAY``)."""
    a = np.asarray(frame)
    if a.dtype == np.uint8 and (a.ndim == 2 or (a.ndim == 3 and a.shape[2] == 1)):
        return np.ascontiguousarray(a.reshape(a.shape[:2]))
    return cv2.cvtColor(to_rgb8(a), cv2.COLOR_RGB2GRAY)


def tracking_factor(width: int, settings: GeometricSettings) -> int:
    """The whole factor (>= 1) by which a frame ``width`` pixels wide is shrunk for tracking."""
    return max(1, int(round(width / settings.track_width_px)))


def _shrunk(grey: np.ndarray, factor: int) -> np.ndarray:
    if factor == 1:
        return grey
    h, w = grey.shape
    return cv2.resize(grey, (w // factor, h // factor), interpolation=cv2.INTER_AREA)


def track_corners(a: np.ndarray, b: np.ndarray, settings: GeometricSettings) -> tuple[np.ndarray, np.ndarray]:
    """Corners of grey image ``a`` [H, W] uint8 and where they are in ``b``: two [N, 2] float32 arrays
    (pixels of these images), kept where both tracks succeed and the backward one returns within
    ``fb_max_px``."""
    empty = np.zeros((0, 2), np.float32)
    pts = cv2.goodFeaturesToTrack(a, maxCorners=settings.max_corners, qualityLevel=settings.corner_quality,
                                  minDistance=settings.min_distance_px, blockSize=5)
    if pts is None:
        return empty, empty
    lk = {"winSize": (settings.lk_window_px, settings.lk_window_px), "maxLevel": settings.lk_levels,
          "criteria": (cv2.TERM_CRITERIA_EPS | cv2.TERM_CRITERIA_COUNT, 20, 0.01)}
    fwd, st1, _ = cv2.calcOpticalFlowPyrLK(a, b, pts, None, **lk)
    back, st2, _ = cv2.calcOpticalFlowPyrLK(b, a, fwd, None, **lk)
    good = (st1[:, 0] == 1) & (st2[:, 0] == 1) & (np.linalg.norm((back - pts)[:, 0], axis=1) < settings.fb_max_px)
    return pts[good, 0], fwd[good, 0]


def sample_depth(disparity: np.ndarray, points: np.ndarray, camera: Camera, baseline_m: float,
                 edge_ratio: float = 0.0, edge_window: int = 3) -> np.ndarray:
    """Metric depth (m, [N] float32, NaN invalid) at ``points`` [N, 2] (pixels of the camera's image)
    from a disparity map [h, w] in fractions of the image width at any size (bilinear)."""
    h, w = disparity.shape
    x = ((points[:, 0] + 0.5) * (w / camera.width) - 0.5).astype(np.float32)[None]
    y = ((points[:, 1] + 0.5) * (h / camera.height) - 0.5).astype(np.float32)[None]
    disparity = np.ascontiguousarray(disparity, np.float32)
    d = cv2.remap(disparity, x, y, cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)[0]
    if edge_ratio > 0:
        kernel = np.ones((edge_window, edge_window), np.uint8)
        spread = cv2.dilate(disparity, kernel) / np.maximum(cv2.erode(disparity, kernel), 1e-6)
        s = cv2.remap(spread, x, y, cv2.INTER_NEAREST, borderMode=cv2.BORDER_REPLICATE)[0]
        d = np.where(s < edge_ratio, d, np.nan)
    return depth_from_disparity_fraction(d, camera.fx, baseline_m, camera.width)


def solve_step(p0: np.ndarray, p1: np.ndarray, z: np.ndarray, K: np.ndarray, settings: GeometricSettings,
               ransac_px: float) -> StepResult:
    """T_{t->t+1} from corners ``p0`` [N, 2] of frame t with depths ``z`` [N] (m) seen at ``p1`` [N, 2]
    in frame t+1 (pixels of the camera ``K`` [3, 3]); ``ransac_px``: the inlier threshold in those pixels."""
    with np.errstate(invalid="ignore"):
        ok = np.isfinite(z) & (z > settings.min_depth_m) & (z < settings.max_depth_m)
    if ok.sum() < settings.min_inliers:
        return StepResult(None, int(ok.sum()), "corners")
    zs = z[ok].astype(np.float64)
    obj = np.stack([(p0[ok, 0] - K[0, 2]) / K[0, 0] * zs, (p0[ok, 1] - K[1, 2]) / K[1, 1] * zs, zs], axis=1)
    img = p1[ok].astype(np.float64)
    found, rvec, tvec, inl = cv2.solvePnPRansac(obj, img, K, None, iterationsCount=100, reprojectionError=ransac_px,
                                                confidence=0.999, flags=cv2.SOLVEPNP_EPNP)
    if not found or inl is None or len(inl) < settings.min_inliers:
        return StepResult(None, 0 if inl is None else len(inl), "inliers")
    idx = inl[:, 0]
    rvec, tvec = cv2.solvePnPRefineLM(obj[idx], img[idx], K, None, rvec, tvec)
    T = np.eye(4)
    T[:3, :3] = cv2.Rodrigues(rvec)[0]
    T[:3, 3] = tvec[:, 0]
    if settings.rotation == "essential":
        R = essential_rotation(p0, p1, K, ransac_px)
        if R is not None:
            T[:3, :3] = R
            T[:3, 3] = translation_given_rotation(obj[idx], img[idx], K, R)
    near = idx[obj[idx, 2] < settings.translation_max_depth_m]
    if settings.translation_max_depth_m > 0 and len(near) >= settings.min_inliers // 2:
        T[:3, 3] = translation_given_rotation(obj[near], img[near], K, T[:3, :3])
    if not np.isfinite(T).all():
        return StepResult(None, len(idx), "inliers")
    return StepResult(T, len(idx))


def essential_rotation(p0: np.ndarray, p1: np.ndarray, K: np.ndarray, ransac_px: float) -> np.ndarray | None:
    """R [3, 3] of T_{t->t+1} from the essential matrix of all tracks (no depth), or None."""
    E, mask = cv2.findEssentialMat(p0.astype(np.float64), p1.astype(np.float64), K, cv2.RANSAC, 0.999, ransac_px)
    if E is None or E.shape != (3, 3):
        return None
    _, R, _, _ = cv2.recoverPose(E, p0.astype(np.float64), p1.astype(np.float64), K, mask=mask)
    return R


def translation_given_rotation(obj: np.ndarray, img: np.ndarray, K: np.ndarray, R: np.ndarray) -> np.ndarray:
    """t [3] (m) that best reprojects points ``obj`` [N, 3] (camera t) to ``img`` [N, 2] with rotation R:
    linear least squares, each row divided by the point's depth (a reprojection error in normalised units)."""
    u = (img[:, 0] - K[0, 2]) / K[0, 0]
    v = (img[:, 1] - K[1, 2]) / K[1, 1]
    X = obj @ R.T
    w = 1.0 / np.maximum(X[:, 2], 1e-3)
    ones, zeros = np.ones_like(u), np.zeros_like(u)
    A = np.concatenate([np.stack([ones, zeros, -u], 1), np.stack([zeros, ones, -v], 1)]) * np.tile(w, 2)[:, None]
    b = np.concatenate([u * X[:, 2] - X[:, 0], v * X[:, 2] - X[:, 1]]) * np.tile(w, 2)
    return np.linalg.lstsq(A, b, rcond=None)[0]


class GeometricOdometry:
    """Feed frames with their disparity one by one; get camera-to-world poses [4, 4] (float64).

    The same contract as ``Odometry``: ``push`` returns the poses that became known (none until
    the pose network's first window of ``snippet`` frames is complete, since a step the geometry
    cannot measure needs it), ``finish`` the rest; one pose per frame, frame 0 = identity.
    """

    def __init__(self, source: PoseSource, settings: GeometricSettings | None = None) -> None:
        self.source = source
        self.settings = settings or GeometricSettings()
        self.n = int(source.snippet)
        self.c = int(source.target_index)
        self.counts: Counter[str] = Counter()  # "geometric", and each fallback reason of FALLBACK_REASONS
        self.frames_pushed = 0
        self._prepared: deque[Any] = deque(maxlen=self.n)
        self._last: tuple[np.ndarray, np.ndarray, Camera, float] | None = None  # tracking image, disparity, ...
        self._steps: list[tuple[int, np.ndarray | None]] = []  # (frame k, T_{k-1->k} or None) not yet emitted
        self._pose = np.eye(4)
        self._size: tuple[int, int] | None = None
        self._finished = False

    def push(self, frame: np.ndarray, disparity: np.ndarray, camera: Camera, baseline_m: float,
             prepared: Any = None, name: str | None = None) -> list[np.ndarray]:
        """Add the next frame and its left disparity [h, w] (fraction of width, any size, as
        ``DepthEstimator.run_network`` gives it); ``camera``: its intrinsics at the frame's size;
        ``baseline_m``: the depth's stereo baseline. Returns the poses that became known."""
        if self._finished:
            raise RuntimeError("GeometricOdometry.push after finish")
        self._size = check_frame_size(self._size, frame, name or f"frame {self.frames_pushed}")
        factor = tracking_factor(self._size[0], self.settings)
        tracking = _shrunk(grey8(frame), factor)
        self._prepared.append(self.source.prepare(frame) if prepared is None else prepared)
        k = self.frames_pushed
        self.frames_pushed += 1
        out: list[np.ndarray] = [np.eye(4)] if k == 0 else []
        if self._last is not None:
            self._steps.append((k, self._measure(self._last, tracking, factor)))
        self._last = (tracking, disparity, camera, float(baseline_m))
        if self.frames_pushed >= self.n:
            out += self._emit()
        return out

    def finish(self, name: object = "the sequence") -> list[np.ndarray]:
        """Ends the stream (every pose was returned by ``push``). BadInputError (naming ``name``) when
        fewer than the pose network's ``snippet`` frames were pushed."""
        self._finished = True
        check_frame_count(self.frames_pushed, self.n, name)
        return []

    def summary(self) -> str:
        """One line: how many steps each method gave, e.g. 'geometric 148 steps, pose network 1 ...'."""
        fallback = sum(v for key, v in self.counts.items() if key != "geometric")
        why = ", ".join(f"{FALLBACK_REASONS[key]}: {v}" for key, v in sorted(self.counts.items())
                        if key != "geometric")
        line = f"steps: geometric {self.counts['geometric']}, pose network {fallback}"
        return line + (f" ({why})" if why else "")

    def _measure(self, last: tuple[np.ndarray, np.ndarray, Camera, float], tracking: np.ndarray,
                 factor: int) -> np.ndarray | None:
        """T_{k-1->k} of the geometry, or None (the reason counted)."""
        a, disparity, camera, baseline = last
        p0, p1 = track_corners(a, tracking, self.settings)
        if factor > 1:  # back to the frame's pixels (pixel centres)
            p0, p1 = (p0 + 0.5) * factor - 0.5, (p1 + 0.5) * factor - 0.5
        if len(p0) < self.settings.min_inliers:
            self.counts["corners"] += 1
            return None
        z = sample_depth(disparity, p0, camera, baseline, self.settings.edge_ratio, self.settings.edge_window)
        step = solve_step(p0, p1, z, camera.matrix, self.settings, self.settings.ransac_px * factor)
        self.counts[step.reason or "geometric"] += 1
        return step.T

    def _emit(self) -> list[np.ndarray]:
        out = []
        for k, T in self._steps:
            if T is None:
                T = self._network_step(k)
            self._pose = self._pose @ invert_transform(T)
            out.append(self._pose.copy())
        self._steps.clear()
        return out

    def _network_step(self, k: int) -> np.ndarray:
        """The pose network's T_{k-1->k} from the window of the last n frames (it holds k-1 and k)."""
        first = self.frames_pushed - self.n  # the window covers frames first..first+n-1
        rel = np.asarray(self.source.relative_poses(list(self._prepared)), dtype=np.float64)
        if rel.shape != (self.n - 1, 4, 4) or not np.isfinite(rel).all():
            raise ModelError(f"non-finite or misshapen relative poses for the window of frames "
                             f"{first}..{first + self.n - 1}")
        to = {j: rel[s] for s, j in enumerate(source_indices(self.n, self.c))}
        to[self.c] = np.eye(4)  # T_{c->j} for each window index j
        i, j = k - 1 - first, k - first
        if not (0 <= i and j < self.n):
            raise BadInputError(f"internal: step {k - 1}->{k} outside the window {first}..{first + self.n - 1}")
        return to[j] @ invert_transform(to[i])  # T_{i->j} = T_{c->j} @ T_{i->c}
