"""Geometric odometry: each step from tracked corners, the depth network's metric depth and PnP.

For each pair of consecutive frames (t, t+1): Shi-Tomasi corners of frame t tracked into frame
t+1 by pyramidal Lucas-Kanade, kept where the backward track returns within ``fb_max_px``;
each corner lifted to 3D with frame t's metric depth (the depth network's disparity, converted
by ``undemon.disparity``; points beyond ``max_depth_m`` are left out, since the far field's
depth is the least sure); the step T_{t->t+1} from ``cv2.solvePnPRansac`` refined on its inliers
(``cv2.solvePnPRefineLM``), then its translation solved again with that rotation, each inlier
weighted by its disparity squared (near points trusted more) and from the corners below the optical
axis alone (``above_axis_weight``: the ground and what stands on it near the camera, which the
depth network reads best; house fronts and tree walls rise above it); then the rotation refined together
with the depths of every corner that motion reprojects within the RANSAC threshold, the far ones
too, the network's disparity a prior of sigma ``depth_prior_sigma``
(``undemon.runtime.depth_prior_step``), and the translation solved again with it, as before. The
scale is the depth's alone (metres), nothing is fitted; ``two_frame_scale`` (off) takes the mean
of that translation and the one frame t+1's depths give (``with_both_frames_scale``). Each step
is solved the same way a second time from the last measured step's motion (its agreeing corners
the start, instead of RANSAC's), and that one is kept unless fewer than ``motion_prior_margin``
times as many corners agree with it: a car's motion changes little between two frames, and far
corners fit a turn traded against a sideways move nearly as well. Frames wider than 1.5 x
``track_width_px`` are tracked shrunk.

Where the geometry cannot measure a step (too few tracked corners with a depth, or too few
inliers: textureless or blurred frames) the pose network's step is used instead (``fallback``
"network"; the pose network runs only for those steps, on the latest window of frames that holds
both frames of the step), or the previous step repeated ("previous": constant motion; identity
before the first). Each is counted in ``GeometricOdometry.counts``. Conventions as
``undemon.runtime.odometry``: T_{t->s} maps camera-t points into camera s; C_{t+1} = C_t @ inv(T_{t->t+1}), C_0 = I.
"""

from __future__ import annotations

from collections import Counter
from concurrent.futures import Future, ThreadPoolExecutor
from dataclasses import dataclass
from typing import Any

import cv2
import numpy as np

from undemon.camera import Camera
from undemon.disparity import depth_from_disparity_fraction
from undemon.errors import BadInputError, ModelError
from undemon.preprocess import to_rgb8
from undemon.runtime.depth_prior_step import refine_with_depth_priors
from undemon.runtime.odometry import PoseSource, check_frame_count, check_frame_size
from undemon.runtime.transforms import invert_transform
from undemon.snippet import source_indices

__all__ = ["GeometricSettings", "GeometricOdometry", "StepResult", "grey8", "track_corners", "solve_step",
           "sample_depth", "FALLBACK_REASONS"]

FALLBACK_REASONS = {"corners": "too few tracked corners with a depth", "inliers": "too few PnP inliers"}
FALLBACK_NAMES = {"network": "pose network", "previous": "previous step repeated"}


@dataclass(frozen=True)
class GeometricSettings:
    """The geometry's settings (pixels are those of the tracking image, see ``track_width_px``)."""

    max_corners: int = 300
    corner_quality: float = 0.005
    min_distance_px: float = 4.0
    lk_window_px: int = 11
    lk_levels: int = 2
    fb_max_px: float = 0.5
    lk_iterations: int = 20
    track_width_px: int = 414      # wider frames are tracked shrunk by a whole factor to about this
    min_depth_m: float = 0.5
    max_depth_m: float = 60.0
    min_disparity_px: float = 1.33  # and points of a smaller disparity (px of the frame: 60 m at 256 px wide)
    ransac_px: float = 1.0
    ransac_iterations: int = 50
    min_inliers: int = 30
    disparity_weight: float = 2.0  # the translation again (R kept), each inlier weighted by its disparity ** this
    above_axis_weight: float = 0.0  # ... and a corner above the optical axis by this (0: the scale from the ground
    min_below_axis: int = 10        # and what stands on it, read best), where at least this many lie below it
    two_frame_scale: bool = False   # the translation the mean of frame t's and frame t+1's depths' (same rotation)
    depth_prior_sigma: float = 0.039  # > 0: the rotation refined with the corners' depths, their disparity's
                                      # sigma (fraction of the image width; 10 px at 256 px wide)
    depth_prior_iterations: int = 8
    motion_prior_margin: float = 0.9  # > 0: each step solved again from the last step's motion, and kept where
                                      # its corners agreeing exceed this times the RANSAC step's (0: off)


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
          "criteria": (cv2.TERM_CRITERIA_EPS | cv2.TERM_CRITERIA_COUNT, settings.lk_iterations, 0.01)}
    fwd, st1, _ = cv2.calcOpticalFlowPyrLK(a, b, pts, None, **lk)
    back, st2, _ = cv2.calcOpticalFlowPyrLK(b, a, fwd, None, **lk)
    good = (st1[:, 0] == 1) & (st2[:, 0] == 1) & (np.linalg.norm((back - pts)[:, 0], axis=1) < settings.fb_max_px)
    return pts[good, 0], fwd[good, 0]


def sample_depth(disparity: np.ndarray, points: np.ndarray, camera: Camera, baseline_m: float) -> np.ndarray:
    """Metric depth (m, [N] float32, NaN invalid) at ``points`` [N, 2] (pixels of the camera's image)
    from a disparity map [h, w] in fractions of the image width at any size (bilinear)."""
    h, w = disparity.shape
    x = ((points[:, 0] + 0.5) * (w / camera.width) - 0.5).astype(np.float32)[None]
    y = ((points[:, 1] + 0.5) * (h / camera.height) - 0.5).astype(np.float32)[None]
    disparity = np.ascontiguousarray(disparity, np.float32)
    d = cv2.remap(disparity, x, y, cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)[0]
    return depth_from_disparity_fraction(d, camera.fx, baseline_m, camera.width)


def solve_step(p0: np.ndarray, p1: np.ndarray, z: np.ndarray, K: np.ndarray, settings: GeometricSettings,
               ransac_px: float, baseline_m: float, width_px: int | None = None,
               prior: np.ndarray | None = None) -> StepResult:
    """T_{t->t+1} from corners ``p0`` [N, 2] of frame t with depths ``z`` [N] (m) seen at ``p1`` [N, 2]
    in frame t+1 (pixels of the camera ``K`` [3, 3]); ``ransac_px``: the inlier threshold in those pixels;
    ``width_px``: the frame's width, for the rotation refined with the depths (None: PnP's step as it is);
    ``prior``: the last step's T [4, 4], a second start (``settings.motion_prior_margin``), or None."""
    ok, obj = _lifted(p0, z, K, settings, baseline_m)
    if ok.sum() < settings.min_inliers:
        return StepResult(None, int(ok.sum()), "corners")
    img = p1[ok].astype(np.float64)
    found, rvec, tvec, inl = cv2.solvePnPRansac(obj, img, K, None, iterationsCount=settings.ransac_iterations,
                                                reprojectionError=ransac_px, confidence=0.999, flags=cv2.SOLVEPNP_EPNP)
    if not found or inl is None or len(inl) < settings.min_inliers:
        return StepResult(None, 0 if inl is None else len(inl), "inliers")
    solved = _StepSolve(p0, p1, z, K, settings, ransac_px, baseline_m, width_px, ok, obj, img)
    step = solved.from_start(rvec, tvec, inl[:, 0])
    if step.T is None or prior is None or settings.motion_prior_margin <= 0:
        return step
    return solved.better_of(step, prior)


@dataclass(frozen=True)
class _StepSolve:
    """One step's corners and settings (``solve_step``'s arguments; ``ok``, ``obj``: ``_lifted``'s mask and
    points, ``img`` [M, 2]: where those corners are seen in frame t+1), solved from a start motion."""

    p0: np.ndarray
    p1: np.ndarray
    z: np.ndarray
    K: np.ndarray
    settings: GeometricSettings
    ransac_px: float
    baseline_m: float
    width_px: int | None
    ok: np.ndarray
    obj: np.ndarray
    img: np.ndarray

    def from_start(self, rvec: np.ndarray, tvec: np.ndarray, idx: np.ndarray) -> StepResult:
        """The step refined (LM) from ``rvec``, ``tvec`` on the corners ``idx`` [K] of ``obj``, its translation
        solved again (near corners trusted more) and its rotation refined with the depths."""
        obj, img, K, settings = self.obj, self.img, self.K, self.settings
        rvec, tvec = cv2.solvePnPRefineLM(obj[idx], img[idx], K, None, rvec, tvec)
        T = np.eye(4)
        T[:3, :3] = cv2.Rodrigues(rvec)[0]
        T[:3, 3] = tvec[:, 0]
        if settings.disparity_weight > 0:  # near points trusted more: the far field's depth is the least sure
            T[:3, 3] = _scale_solve(obj[idx], img[idx], K, T[:3, :3], settings)
        if not np.isfinite(T).all():
            return StepResult(None, len(idx), "inliers")
        step = StepResult(T, len(idx))
        if self.width_px and settings.depth_prior_sigma > 0:
            return _with_refined_rotation(step, self.p0, self.p1, self.z, (self.ok, obj), K, settings, self.ransac_px,
                                          self.baseline_m, self.width_px)
        return step

    def agreeing(self, T: np.ndarray) -> np.ndarray:
        """Indices of the corners that ``T`` [4, 4] reprojects within ``ransac_px`` at their depth."""
        q = self.obj @ T[:3, :3].T + T[:3, 3]
        seen = q[:, :2] / np.maximum(q[:, 2:], 1e-6) * self.K[[0, 1], [0, 1]] + self.K[[0, 1], [2, 2]]
        return np.flatnonzero((q[:, 2] > 1e-6) & (np.linalg.norm(seen - self.img, axis=1) < self.ransac_px))

    def better_of(self, step: StepResult, prior: np.ndarray) -> StepResult:
        """``step`` or the step solved from the last step's motion ``prior`` [4, 4] (its agreeing corners the
        start), whichever more corners agree with; the latter wins ties within ``motion_prior_margin``:
        a car's motion changes little between frames, and far corners fit a turn traded against a
        sideways move nearly as well."""
        seed = self.agreeing(prior)
        if len(seed) < self.settings.min_inliers:
            return step
        other = self.from_start(cv2.Rodrigues(prior[:3, :3])[0], prior[:3, 3].reshape(3, 1).copy(), seed)
        if other.T is None:
            return step
        keep = len(self.agreeing(other.T)) > self.settings.motion_prior_margin * len(self.agreeing(step.T))
        return other if keep else step


def _lifted(p0: np.ndarray, z: np.ndarray, K: np.ndarray, settings: GeometricSettings,
            baseline_m: float) -> tuple[np.ndarray, np.ndarray]:
    """(mask [N] of the corners PnP takes, their points [M, 3] in camera t, m): a depth in
    ``min_depth_m``..``max_depth_m`` and a disparity of at least ``min_disparity_px``."""
    far = settings.max_depth_m
    if settings.min_disparity_px > 0:  # the far field: a depth whose disparity is a pixel or two is the least sure
        far = min(far, K[0, 0] * baseline_m / settings.min_disparity_px)
    with np.errstate(invalid="ignore"):
        ok = np.isfinite(z) & (z > settings.min_depth_m) & (z < far)
    zs = z[ok].astype(np.float64)
    return ok, np.stack([(p0[ok, 0] - K[0, 2]) / K[0, 0] * zs, (p0[ok, 1] - K[1, 2]) / K[1, 1] * zs, zs], axis=1)


def _reprojection_px(T: np.ndarray, rays: np.ndarray, rho: np.ndarray, p1: np.ndarray, K: np.ndarray) -> np.ndarray:
    """[N] px from ``p1`` [N, 2] to where T moves the corners of normalised ``rays`` [N, 3] at inverse
    depths ``rho`` [N] (1/m)."""
    q = rays @ T[:3, :3].T + rho[:, None] * T[:3, 3]
    seen = q[:, :2] / np.maximum(q[:, 2:], 1e-6) * K[[0, 1], [0, 1]] + K[[0, 1], [2, 2]]
    return np.linalg.norm(seen - p1, axis=1)


def _with_refined_rotation(step: StepResult, p0: np.ndarray, p1: np.ndarray, z: np.ndarray,
                           lifted: tuple[np.ndarray, np.ndarray], K: np.ndarray, settings: GeometricSettings,
                           ransac_px: float, baseline_m: float, width_px: int) -> StepResult:
    """``step`` with the rotation of ``refine_with_depth_priors`` over every corner (the far ones too) that
    its motion reprojects within ``ransac_px`` at its depth (Huber from ``ransac_px``), and the translation
    solved again with that rotation from the depths of PnP's corners (``lifted``: ``_lifted``'s mask and
    points) it reprojects within 2 x ``ransac_px`` (disparity-weighted). The refinement's own translation
    is not kept: fitted against depths triangulated from one short step, its scale comes out long.
    ``step`` itself where too few corners are left or the result is not finite."""
    with np.errstate(invalid="ignore", divide="ignore"):
        has_depth = np.isfinite(z) & (z > settings.min_depth_m)
        rho0 = np.where(has_depth, 1.0 / np.where(has_depth, z, 1.0), 0.0).astype(np.float64)
    rays = np.stack([(p0[:, 0] - K[0, 2]) / K[0, 0], (p0[:, 1] - K[1, 2]) / K[1, 1], np.ones(len(p0))], 1)
    use = has_depth & (_reprojection_px(step.T, rays, rho0, p1, K) < ransac_px)
    if use.sum() < settings.min_inliers:
        return step
    sigma_rho = settings.depth_prior_sigma * width_px / (K[0, 0] * baseline_m)  # 1/m
    refined = refine_with_depth_priors(step.T, p0[use].astype(np.float64), p1[use].astype(np.float64), rho0[use], K,
                                       np.full(int(use.sum()), sigma_rho), ransac_px, settings.depth_prior_iterations)
    ok, obj = lifted
    near = _reprojection_px(refined, rays[ok], rho0[ok], p1[ok], K) < 2 * ransac_px
    if near.sum() < settings.min_inliers or not np.isfinite(refined).all():
        return step
    T = refined.copy()
    T[:3, 3] = _scale_solve(obj[near], p1[ok][near].astype(np.float64), K, T[:3, :3], settings)
    return StepResult(T, step.inliers) if np.isfinite(T).all() else step


def with_both_frames_scale(T: np.ndarray, p0: np.ndarray, p1: np.ndarray, z1: np.ndarray, K: np.ndarray,
                           settings: GeometricSettings, ransac_px: float, baseline_m: float) -> np.ndarray:
    """T_{t->t+1} [4, 4] with its translation the mean of its own (from frame t's depths) and the one
    frame t+1's depths ``z1`` [N] (m, at ``p1``) give with the same rotation: the corners of frame t+1
    lifted, those the inverse step reprojects within 2 x ``ransac_px`` into frame t, solved as the
    step's own (``_scale_solve``). ``T`` itself where too few corners are left."""
    ok, obj = _lifted(p1, z1, K, settings, baseline_m)
    back = invert_transform(T)
    seen = obj @ back[:3, :3].T + back[:3, 3]
    img = p0[ok].astype(np.float64)
    err = np.linalg.norm(seen[:, :2] / np.maximum(seen[:, 2:], 1e-6) * K[[0, 1], [0, 1]] + K[[0, 1], [2, 2]] - img,
                         axis=1)
    near = err < 2 * ransac_px
    if near.sum() < settings.min_inliers:
        return T
    t_back = _scale_solve(obj[near], img[near], K, back[:3, :3], settings)  # T_{t+1->t}'s translation
    out = T.copy()
    out[:3, 3] = 0.5 * (T[:3, 3] - T[:3, :3] @ t_back)
    return out if np.isfinite(out).all() else T


def _scale_solve(obj: np.ndarray, img: np.ndarray, K: np.ndarray, R: np.ndarray,
                 settings: GeometricSettings) -> np.ndarray:
    """The step's translation (m) given R: ``translation_given_rotation`` with the settings' weights."""
    return translation_given_rotation(obj, img, K, R, settings.disparity_weight, settings.above_axis_weight,
                                      settings.min_below_axis)


def translation_given_rotation(obj: np.ndarray, img: np.ndarray, K: np.ndarray, R: np.ndarray,
                               power: float = 0.0, above_weight: float = 1.0, min_below: int = 0) -> np.ndarray:
    """t [3] (m) that best reprojects points ``obj`` [N, 3] (camera t, m) to ``img`` [N, 2] (px) with rotation
    R [3, 3]: linear least squares, each row divided by the point's depth (a reprojection error in normalised
    units) and weighted by its disparity (1 / depth) ** ``power``; a point above the optical axis (camera
    y < 0) counts ``above_weight`` times (0: left out) where at least ``min_below`` points lie below it."""
    below = obj[:, 1] > 0
    factor = np.ones(len(obj))
    if above_weight != 1.0 and below.sum() >= max(min_below, 1):
        factor = np.where(below, 1.0, np.sqrt(above_weight))
        obj, img, factor = obj[factor > 0], img[factor > 0], factor[factor > 0]
    u = (img[:, 0] - K[0, 2]) / K[0, 0]
    v = (img[:, 1] - K[1, 2]) / K[1, 1]
    X = obj @ R.T
    w = factor / np.maximum(X[:, 2], 1e-3) / np.maximum(obj[:, 2], 1e-3) ** power
    ones, zeros = np.ones_like(u), np.zeros_like(u)
    A = np.concatenate([np.stack([ones, zeros, -u], 1), np.stack([zeros, ones, -v], 1)]) * np.tile(w, 2)[:, None]
    b = np.concatenate([u * X[:, 2] - X[:, 0], v * X[:, 2] - X[:, 1]]) * np.tile(w, 2)
    return np.linalg.lstsq(A, b, rcond=None)[0]


class GeometricOdometry:
    """Feed frames with their disparity one by one; get camera-to-world poses [4, 4] (float64).

    The same contract as ``Odometry``: ``push`` returns the poses that became known (none until
    the pose network's first window of ``snippet`` frames is complete, since a step the geometry
    cannot measure needs it), ``finish`` the rest; one pose per frame, frame 0 = identity.
    ``pipelined``: each step is measured on a worker thread while the caller runs the next frame's
    depth network, so each pose is returned one push later (``finish`` returns the last).
    """

    def __init__(self, source: PoseSource, settings: GeometricSettings | None = None,
                 fallback: str = "network", pipelined: bool = False) -> None:
        if fallback not in FALLBACK_NAMES:
            raise BadInputError(f"geometric odometry fallback must be one of {', '.join(FALLBACK_NAMES)}, "
                                f"got {fallback!r}")
        self.source = source
        self.settings = settings or GeometricSettings()
        self.fallback = fallback
        self.n = int(source.snippet)
        self.c = int(source.target_index)
        self.counts: Counter[str] = Counter()  # "geometric", and each fallback reason of FALLBACK_REASONS
        self.frames_pushed = 0
        self._previous = np.eye(4)  # the last step emitted (the "previous" fallback)
        self._last_measured: np.ndarray | None = None  # the geometry's last step (None: it failed), on the worker
        self._prepared: dict[int, Any] = {}  # frame index -> the pose network's input (fallback "network")
        self._last: tuple[np.ndarray, np.ndarray, Camera, float] | None = None  # tracking image, disparity, ...
        self._steps: list[tuple[int, Future]] = []  # (frame k, T_{k-1->k} or None) not yet emitted
        self._worker = ThreadPoolExecutor(1, thread_name_prefix="undemon-geometric") if pipelined else None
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
        k = self.frames_pushed
        if self.fallback == "network":
            self._prepared[k] = self.source.prepare(frame) if prepared is None else prepared
        self.frames_pushed += 1
        out: list[np.ndarray] = [np.eye(4)] if k == 0 else []
        if self._last is not None:
            args = (self._last, tracking, factor, disparity)
            future = self._worker.submit(self._measure, *args) if self._worker else _done(self._measure(*args))
            self._steps.append((k, future))
        self._last = (tracking, disparity, camera, float(baseline_m))
        if self.frames_pushed >= self.n:
            out += self._emit(keep=1 if self._worker else 0)
        return out

    def finish(self, name: object = "the sequence") -> list[np.ndarray]:
        """Ends the stream: the poses not returned yet (``pipelined``: the last). BadInputError (naming
        ``name``) when fewer than the pose network's ``snippet`` frames were pushed."""
        self._finished = True
        try:
            check_frame_count(self.frames_pushed, self.n, name)
            return self._emit(keep=0)
        finally:
            if self._worker is not None:
                self._worker.shutdown(wait=True)

    def summary(self) -> str:
        """One line: how many steps each method gave, e.g. 'steps: geometric 148, pose network 1 (...)'."""
        fallback = sum(v for key, v in self.counts.items() if key != "geometric")
        why = ", ".join(f"{FALLBACK_REASONS[key]}: {v}" for key, v in sorted(self.counts.items())
                        if key != "geometric")
        line = f"steps: geometric {self.counts['geometric']}, {FALLBACK_NAMES[self.fallback]} {fallback}"
        return line + (f" ({why})" if why else "")

    def _measure(self, last: tuple[np.ndarray, np.ndarray, Camera, float], tracking: np.ndarray,
                 factor: int, disparity: np.ndarray) -> np.ndarray | None:
        """T_{k-1->k} of the geometry, or None (the reason counted); ``disparity``: frame k's."""
        a, disparity0, camera, baseline = last
        p0, p1 = track_corners(a, tracking, self.settings)
        if factor > 1:  # back to the frame's pixels (pixel centres)
            p0, p1 = (p0 + 0.5) * factor - 0.5, (p1 + 0.5) * factor - 0.5
        if len(p0) < self.settings.min_inliers:
            self.counts["corners"] += 1
            self._last_measured = None
            return None
        z = sample_depth(disparity0, p0, camera, baseline)
        ransac_px = self.settings.ransac_px * factor
        step = solve_step(p0, p1, z, camera.matrix, self.settings, ransac_px, baseline, camera.width,
                          prior=self._last_measured)
        self._last_measured = step.T
        self.counts[step.reason or "geometric"] += 1
        if step.T is None or not self.settings.two_frame_scale:
            return step.T
        z1 = sample_depth(disparity, p1, camera, baseline)
        return with_both_frames_scale(step.T, p0, p1, z1, camera.matrix, self.settings, ransac_px, baseline)

    def _emit(self, keep: int) -> list[np.ndarray]:
        """The poses of the pending steps but the last ``keep`` (still measured on the worker)."""
        out = []
        ready, self._steps = self._steps[:len(self._steps) - keep], self._steps[len(self._steps) - keep:]
        for k, future in ready:
            T = future.result()
            if T is None:
                T = self._network_step(k) if self.fallback == "network" else self._previous
            self._previous = T
            self._pose = self._pose @ invert_transform(T)
            out.append(self._pose.copy())
        first_needed = min([k for k, _ in self._steps], default=self.frames_pushed) - self.n
        for index in [i for i in self._prepared if i < first_needed]:
            del self._prepared[index]
        return out

    def _network_step(self, k: int) -> np.ndarray:
        """The pose network's T_{k-1->k} from the window of n frames that ends at k (or the first)."""
        first = max(0, k - self.n + 1)  # the window covers frames first..first+n-1
        rel = np.asarray(self.source.relative_poses([self._prepared[first + i] for i in range(self.n)]),
                         dtype=np.float64)
        if rel.shape != (self.n - 1, 4, 4) or not np.isfinite(rel).all():
            raise ModelError(f"non-finite or misshapen relative poses for the window of frames "
                             f"{first}..{first + self.n - 1}")
        to = {j: rel[s] for s, j in enumerate(source_indices(self.n, self.c))}
        to[self.c] = np.eye(4)  # T_{c->j} for each window index j
        i, j = k - 1 - first, k - first
        return to[j] @ invert_transform(to[i])  # T_{i->j} = T_{c->j} @ T_{i->c}


def _done(value: Any) -> Future:
    """A finished future holding ``value`` (the steps measured on the caller's thread)."""
    future: Future = Future()
    future.set_result(value)
    return future
