"""Probe: a windowed refinement (motion-only bundle adjustment over the last N frames) of the geometric odometry.

"current": runtime/geometric.py as committed (GeometricOdometry, default settings, the pose network's step
as the fallback: --method auto). "window": the same steps as the initial guess, then corner tracks kept alive
across frames (Shi-Tomasi corners topped up to max_corners each frame away from the live tracks, pyramidal
Lucas-Kanade frame to frame with the same forward-backward check), each track's 3D point lifted once from the
metric depth of the frame where it was first seen (the same near / far limits as solve_step), and the last N
camera poses refined jointly by minimising the reprojection error of every track's observations in the window
(scipy.optimize.least_squares, soft_l1 loss of scale ransac_px; the window's first pose fixed; a track first
seen before the window is a fixed world point). Options: "p": each residual weighted by min(1, Z_REF / z) ** p
(z: the track's depth where first seen; near points trusted more); "sd": also a per-track inverse-depth
correction with a prior of sd pixels of disparity (None: the points fixed). Poses: "lag" (each pose as it
leaves the window, the last N-1 from the last window: N-1 frames of latency) and "latest" (each frame's pose
right after the window ending at it was refined: no latency).

Depth: the depth network's (models/default via ModelBundle.load(None), DepthEstimator.run_network, as
undemon-infer odometry runs it) or the drives' exact rendered depth fed as the network's output would be
(disparity in fractions of the width), as ../geometric-odometry-2026-12-24-1101/exact_depth.py does.
Scored with undemon.eval.pose_eval.evaluate_poses (snippet 3): t_err %, snippet ATE m, path length ratio.

    python window_probe.py DATA_DIR REAL_DIR CONFIGS [net,exact,real] > window_probe-DATE-HHMM.txt
    CONFIGS: comma-separated N:p:sd, e.g. 3:0:-,4:2:-,4:0:1.0   (sd "-": points fixed)
"""
from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # small dense solves: threads only contend on a shared machine

import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import cv2
import numpy as np
from scipy.optimize import least_squares
from scipy.sparse import coo_matrix, csr_matrix

from undemon.camera import Camera
from undemon.disparity import disparity_px_from_depth
from undemon.eval.pose_eval import PoseSequence, evaluate_poses
from undemon.formats.calib import camera_from_odometry_calib
from undemon.formats.depth_png import read_depth_png
from undemon.formats.image import read_image
from undemon.formats.poses import read_kitti_poses
from undemon.runtime.bundle import ModelBundle
from undemon.runtime.depth import DepthEstimator
from undemon.runtime.geometric import (GeometricOdometry, GeometricSettings, _shrunk, grey8, sample_depth,
                                       tracking_factor)
from undemon.runtime.motion import PoseNetSource

SETS = ("heldout", "heldout-wide", "heldout-close")
Z_REF = 5.0  # m: points nearer than this get weight 1
CACHE = Path("/tmp/undemon-window-probe-cache")
REAL_CAMERA = (718.856, 607.1928, 185.2157)  # fx, cx, cy of the real grey drive (flags of undemon-infer)


@dataclass
class Config:
    n: int
    p: float = 0.0
    sd: float | None = None
    tp: float = 0.0       # > 0: then the translations again (rotations kept), weights min(1, Z_REF / z) ** tp
    gate: float = 4.0     # observations farther than gate * ransac_px from the initial guess left out
    loss: str = "soft_l1"

    @property
    def name(self) -> str:
        depth = "pts fixed" if self.sd is None else f"inv-depth sd={self.sd:g}px"
        return f"N={self.n} p={self.p:g} tp={self.tp:g} gate={self.gate:g} {self.loss} {depth}"


@dataclass
class Tracks:
    """Every track: its anchor frame, its ray [3] and inverse depth (1/m) there; observations per frame."""
    anchor: list = field(default_factory=list)
    ray: list = field(default_factory=list)
    rho0: list = field(default_factory=list)
    rho: np.ndarray = field(default_factory=lambda: np.zeros(0))
    obs: dict = field(default_factory=dict)  # frame -> (track ids [M], pixels [M, 2] of the frame)


def rodrigues(w: np.ndarray) -> np.ndarray:
    """Rotation matrices [M, 3, 3] of rotation vectors w [M, 3] (rad)."""
    th = np.linalg.norm(w, axis=1)[:, None, None]
    k = w / np.maximum(th[:, :, 0], 1e-12)
    kx = np.zeros((len(w), 3, 3))
    kx[:, 0, 1], kx[:, 0, 2], kx[:, 1, 2] = -k[:, 2], k[:, 1], -k[:, 0]
    kx = kx - kx.transpose(0, 2, 1)
    return np.eye(3) + np.sin(th) * kx + (1 - np.cos(th)) * kx @ kx


def lift_new(tr: Tracks, k: int, pts: np.ndarray, disp: np.ndarray, cam: Camera, base: float,
             s: GeometricSettings) -> np.ndarray:
    """Add corners ``pts`` [M, 2] (frame pixels) of frame k with a valid depth as tracks; their ids (-1: none)."""
    if len(pts) == 0:
        return np.zeros(0, int)
    z = sample_depth(disp, pts, cam, base)
    far = min(s.max_depth_m, cam.fx * base / s.min_disparity_px)
    with np.errstate(invalid="ignore"):
        ok = np.isfinite(z) & (z > s.min_depth_m) & (z < far)
    ids = np.full(len(pts), -1)
    first = len(tr.anchor)
    ids[ok] = np.arange(first, first + ok.sum())
    for p, zz in zip(pts[ok], z[ok]):
        tr.anchor.append(k)
        tr.ray.append([(p[0] - cam.cx) / cam.fx, (p[1] - cam.cy) / cam.fy, 1.0])
        tr.rho0.append(1.0 / zz)
    tr.rho = np.concatenate([tr.rho, 1.0 / z[ok].astype(np.float64)])
    return ids


def residuals(x: np.ndarray, C: np.ndarray, w0: int, k: int, data: tuple, cam: Camera, cfg: Config) -> np.ndarray:
    """Weighted reprojection residuals (px) of the window's observations, then the inverse-depth priors."""
    ids, frame, px, anchor, ray, rho0, weight, rho_fixed = data
    nf = k - w0
    Cw, _ = perturbed(x, C, w0, k)
    rho = rho_fixed if cfg.sd is None else x[6 * nf:]
    Xa = ray / rho[:, None]
    Ca = Cw[anchor]
    Xw = np.einsum("nij,nj->ni", Ca[:, :3, :3], Xa) + Ca[:, :3, 3]
    Cj = Cw[frame]
    Xj = np.einsum("nji,nj->ni", Cj[:, :3, :3], Xw[ids] - Cj[:, :3, 3])
    z = np.maximum(Xj[:, 2], 1e-3)
    u = cam.fx * Xj[:, 0] / z + cam.cx - px[:, 0]
    v = cam.fy * Xj[:, 1] / z + cam.cy - px[:, 1]
    r = np.concatenate([u * weight[ids], v * weight[ids]])
    if cfg.sd is None:
        return r
    return np.concatenate([r, (rho - rho0) * cam.fx * BASE[0] / cfg.sd])


BASE = [0.54]


def perturbed(x: np.ndarray, C: np.ndarray, w0: int, k: int) -> tuple[np.ndarray, np.ndarray]:
    """Poses C with frames w0+1..k moved by x (rotation vectors, then translations, in each camera's frame)."""
    nf = k - w0
    Cw = C.copy()
    dR = rodrigues(x[:3 * nf].reshape(nf, 3))
    dt = x[3 * nf:6 * nf].reshape(nf, 3)
    Cw[w0 + 1:k + 1, :3, :3] = C[w0 + 1:k + 1, :3, :3] @ dR
    Cw[w0 + 1:k + 1, :3, 3] = C[w0 + 1:k + 1, :3, 3] + np.einsum("nij,nj->ni", C[w0 + 1:k + 1, :3, :3], dt)
    return Cw, dR


def skew(v: np.ndarray) -> np.ndarray:
    """[M, 3, 3] cross-product matrices of v [M, 3]."""
    s = np.zeros((len(v), 3, 3))
    s[:, 0, 1], s[:, 0, 2], s[:, 1, 2] = -v[:, 2], v[:, 1], -v[:, 0]
    return s - s.transpose(0, 2, 1)


def jacobian(x: np.ndarray, C: np.ndarray, w0: int, k: int, data: tuple, cam: Camera, cfg: Config) -> csr_matrix:
    """The analytic sparse Jacobian of ``residuals`` with the inverse-depth correction (first order in the
    rotation increments, which are small: the initial guess is the current method's)."""
    ids, frame, px, anchor, ray, rho0, weight, _ = data
    nf, m, nt = k - w0, len(ids), len(rho0)
    Cw, dR = perturbed(x, C, w0, k)
    rho = x[6 * nf:]
    Xa = ray / rho[:, None]
    Ra, ta = Cw[anchor, :3, :3], Cw[anchor, :3, 3]
    Xw = np.einsum("nij,nj->ni", Ra, Xa) + ta
    RjT = Cw[frame, :3, :3].transpose(0, 2, 1)
    Xj = np.einsum("nij,nj->ni", RjT, Xw[ids] - Cw[frame, :3, 3])
    z = np.maximum(Xj[:, 2], 1e-3)
    P = np.zeros((m, 2, 3))
    P[:, 0, 0], P[:, 0, 2] = cam.fx / z, -cam.fx * Xj[:, 0] / z ** 2
    P[:, 1, 1], P[:, 1, 2] = cam.fy / z, -cam.fy * Xj[:, 1] / z ** 2
    P *= weight[ids][:, None, None]
    rows, cols, vals = [], [], []

    def put(block: np.ndarray, sel: np.ndarray, col0: np.ndarray) -> None:  # block [m, 2, q] at columns col0 + 0..q-1
        i = np.nonzero(sel)[0]
        for r, off in ((0, 0), (1, m)):
            for q in range(block.shape[2]):
                rows.append(i + off)
                cols.append(col0[i] + q)
                vals.append(block[i, r, q])
    fj = np.clip(frame - w0 - 1, 0, None)
    dRj = np.concatenate([np.eye(3)[None], dR])[frame - w0]
    put(P @ skew(Xj), frame > w0, 3 * fj)
    put(-P @ dRj.transpose(0, 2, 1), frame > w0, 3 * nf + 3 * fj)
    a = anchor[ids]
    fa = np.clip(a - w0 - 1, 0, None)
    dRa = np.concatenate([np.eye(3)[None], dR])[np.clip(a - w0, 0, None)]
    PR = P @ RjT
    put(PR @ (-Ra[ids] @ skew(Xa[ids])), a > w0, 3 * fa)
    put(PR @ (Ra[ids] @ dRa.transpose(0, 2, 1)), a > w0, 3 * nf + 3 * fa)
    put(PR @ (Ra[ids] @ (-ray[ids] / rho[ids, None] ** 2)[:, :, None]), np.ones(m, bool), 6 * nf + ids)
    rows.append(2 * m + np.arange(nt))
    cols.append(6 * nf + np.arange(nt))
    vals.append(np.full(nt, cam.fx * BASE[0] / cfg.sd))
    return coo_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
                      shape=(2 * m + nt, len(x))).tocsr()


def window_data(tr: Tracks, w0: int, k: int, cfg: Config) -> tuple | None:
    """The observations in frames w0+1..k of the tracks first seen before them, indexed per track."""
    rows = [(tr.obs[j][0], np.full(len(tr.obs[j][0]), j), tr.obs[j][1]) for j in range(w0, k + 1)]
    ids = np.concatenate([r[0] for r in rows])
    frame = np.concatenate([r[1] for r in rows])
    px = np.concatenate([r[2] for r in rows])
    anchor_all = np.asarray(tr.anchor)
    keep = anchor_all[ids] < frame
    ids, frame, px = ids[keep], frame[keep], px[keep]
    if len(ids) < 20:
        return None
    uniq, local = np.unique(ids, return_inverse=True)
    rho0 = np.asarray(tr.rho0)[uniq]
    weight = np.minimum(1.0, Z_REF * rho0) ** cfg.p
    return (local, frame, px, anchor_all[uniq], np.asarray(tr.ray)[uniq], rho0, weight, tr.rho[uniq]), uniq


def refine(C: np.ndarray, tr: Tracks, w0: int, k: int, cam: Camera, cfg: Config, scale_px: float) -> None:
    """Refine poses C[w0+1..k] in place (and the tracks' inverse depths with ``cfg.sd``)."""
    got = window_data(tr, w0, k, cfg)
    if got is None:
        return
    data, uniq = got
    nf = k - w0
    x0 = np.zeros(6 * nf) if cfg.sd is None else np.concatenate([np.zeros(6 * nf), data[7]])
    r0 = residuals(x0, C, w0, k, data, cam, cfg)
    m = len(data[0])
    err = np.hypot(r0[:m], r0[m:2 * m]) / np.maximum(data[6][data[0]], 1e-9)
    gate = err < cfg.gate * scale_px  # the initial guess' outliers left out
    data = (data[0][gate], data[1][gate], data[2][gate]) + data[3:]
    if gate.sum() < 20:
        return
    jac = "2-point" if cfg.sd is None else jacobian  # the points fixed: 6 (N-1) columns, numerical
    sol = least_squares(residuals, x0, jac=jac, args=(C, w0, k, data, cam, cfg), loss=cfg.loss, f_scale=scale_px,
                        x_scale="jac", max_nfev=50, method="trf")
    x = sol.x
    if cfg.tp > 0:  # the translations again, the rotations kept, near points trusted more
        wt = np.minimum(1.0, Z_REF * data[5]) ** cfg.tp
        data_t = data[:6] + (wt,) + data[7:]
        fixed = x.copy()

        def f(t: np.ndarray) -> np.ndarray:
            y = fixed.copy()
            y[3 * nf:6 * nf] = t
            return residuals(y, C, w0, k, data_t, cam, cfg)
        x[3 * nf:6 * nf] = least_squares(f, x[3 * nf:6 * nf], loss=cfg.loss, f_scale=scale_px, x_scale="jac",
                                         max_nfev=50, method="trf").x
    dR = rodrigues(x[:3 * nf].reshape(nf, 3))
    dt = x[3 * nf:6 * nf].reshape(nf, 3)
    C[w0 + 1:k + 1, :3, 3] = C[w0 + 1:k + 1, :3, 3] + np.einsum("nij,nj->ni", C[w0 + 1:k + 1, :3, :3], dt)
    C[w0 + 1:k + 1, :3, :3] = C[w0 + 1:k + 1, :3, :3] @ dR
    if cfg.sd is not None:
        tr.rho[uniq] = np.maximum(x[6 * nf:], 1e-4)


def track_live(a: np.ndarray, b: np.ndarray, pts: np.ndarray, s: GeometricSettings) -> tuple[np.ndarray, np.ndarray]:
    """Where tracking-image points ``pts`` [M, 2] of ``a`` are in ``b``, and which survived (forward-backward)."""
    if len(pts) == 0:
        return pts, np.zeros(0, bool)
    lk = {"winSize": (s.lk_window_px, s.lk_window_px), "maxLevel": s.lk_levels,
          "criteria": (cv2.TERM_CRITERIA_EPS | cv2.TERM_CRITERIA_COUNT, s.lk_iterations, 0.01)}
    p = pts.astype(np.float32)[:, None]
    fwd, st1, _ = cv2.calcOpticalFlowPyrLK(a, b, p, None, **lk)
    back, st2, _ = cv2.calcOpticalFlowPyrLK(b, a, fwd, None, **lk)
    good = (st1[:, 0] == 1) & (st2[:, 0] == 1) & (np.linalg.norm((back - p)[:, 0], axis=1) < s.fb_max_px)
    return fwd[:, 0], good


def detect(img: np.ndarray, live: np.ndarray, s: GeometricSettings) -> np.ndarray:
    """New Shi-Tomasi corners [M, 2] (tracking pixels) away from the live tracks, up to max_corners in all."""
    want = s.max_corners - len(live)
    if want <= 0:
        return np.zeros((0, 2), np.float32)
    mask = np.full(img.shape, 255, np.uint8)
    for x, y in live:
        cv2.circle(mask, (int(round(x)), int(round(y))), int(s.min_distance_px), 0, -1)
    pts = cv2.goodFeaturesToTrack(img, maxCorners=want, qualityLevel=s.corner_quality,
                                  minDistance=s.min_distance_px, blockSize=5, mask=mask)
    return np.zeros((0, 2), np.float32) if pts is None else pts[:, 0]


def windowed(images: list, disps: list, cam: Camera, base: float, initial: np.ndarray, cfg: Config,
             s: GeometricSettings) -> tuple[np.ndarray, np.ndarray]:
    """(poses "lag", poses "latest") [K, 4, 4] of the window variant started from the ``initial`` poses' steps."""
    factor = tracking_factor(images[0].shape[1], s)
    to_frame = (lambda p: (p + 0.5) * factor - 0.5) if factor > 1 else (lambda p: p)
    scale_px = s.ransac_px * factor
    C = np.zeros_like(initial)
    C[0] = initial[0]
    latest = C.copy()
    tr = Tracks()
    prev = _shrunk(grey8(images[0]), factor)
    live_ids, live_pts = np.zeros(0, int), np.zeros((0, 2), np.float32)
    for k in range(len(images)):
        img = _shrunk(grey8(images[k]), factor)
        if k > 0:
            C[k] = C[k - 1] @ (np.linalg.inv(initial[k - 1]) @ initial[k])  # the current method's step
            moved, good = track_live(prev, img, live_pts, s)
            live_ids, live_pts = live_ids[good], moved[good]
            tr.obs[k] = (live_ids, to_frame(live_pts).astype(np.float64))
            if k >= 2 or cfg.n == 2:
                refine(C, tr, max(0, k - cfg.n + 1), k, cam, cfg, scale_px)
        latest[k] = C[k]
        new = detect(img, live_pts, s)
        ids = lift_new(tr, k, to_frame(new).astype(np.float64), disps[k], cam, base, s)
        live_ids = np.concatenate([live_ids, ids[ids >= 0]])
        live_pts = np.concatenate([live_pts, new[ids >= 0]]).astype(np.float32)
        prev_obs = tr.obs.get(k, (np.zeros(0, int), np.zeros((0, 2))))
        tr.obs[k] = (np.concatenate([prev_obs[0], ids[ids >= 0]]),
                     np.concatenate([prev_obs[1], to_frame(new[ids >= 0]).astype(np.float64)]))
        prev = img
    return C, latest


def current(images: list, disps: list, cam: Camera, base: float, source: PoseNetSource) -> np.ndarray:
    """The committed method's poses [K, 4, 4] (fallback: the pose network, as --method auto)."""
    odo = GeometricOdometry(source)
    poses = [p for im, d in zip(images, disps) for p in odo.push(im, d, cam, base)]
    return np.stack(poses + odo.finish())


def load_synth(seq: Path, depth: DepthEstimator, base: float) -> tuple:
    files = sorted((seq / "image_2").glob("*.png"))
    images = [read_image(f) for f in files]
    cam, _ = camera_from_odometry_calib(seq / "calib.txt", images[0].shape[1], images[0].shape[0])
    net = network_disparity(f"{seq.parent.parent.name}_{seq.name}", images, depth)
    with np.errstate(divide="ignore"):
        exact = [disparity_px_from_depth(np.where(g > 0, g, np.nan), cam.fx, base) / cam.width
                 for g in (read_depth_png(seq / "depth_2" / f"{f.stem}.png") for f in files)]
    return images, cam, net, exact


def network_disparity(key: str, images: list, depth: DepthEstimator) -> list:
    """The depth network's disparity per frame, cached outside the repository (the same model and input)."""
    path = CACHE / f"{key}.npy"
    if path.exists():
        return list(np.load(path))
    d = np.stack([depth.run_network(depth.network_input(im)) for im in images])
    CACHE.mkdir(parents=True, exist_ok=True)
    np.save(path, d)
    return list(d)


def score(name: str, gt: np.ndarray, P: np.ndarray) -> tuple[float, float, float]:
    m = evaluate_poses([PoseSequence(name, gt, P)], snippet=3).per_sequence[name]
    return m["t_err_pct"], m["ate_snippet_m"], m["length_ratio"]


def run_drive(label: str, images, cam, disps, base, gt, source, configs, s) -> None:
    t0 = time.time()
    P0 = current(images, disps, cam, base, source)
    rows = [("current", score(label, gt, P0), time.time() - t0)]
    for cfg in configs:
        t0 = time.time()
        lag, latest = windowed(images, disps, cam, base, P0, cfg, s)
        dt = time.time() - t0
        rows += [(cfg.name + " lag", score(label, gt, lag), dt), (cfg.name + " latest", score(label, gt, latest), dt)]
    for name, (t, a, length), dt in rows:
        print(f"{label:28} {name:44} t_err {t:6.2f}%  ATE snip {a:.4f} m  length {length:.3f}  ({dt:.1f} s)",
              flush=True)


def parse(spec: str) -> list[Config]:
    out = []
    for item in spec.split(","):  # N:p:sd[:tp[:gate[:loss]]]
        n, p, sd, *rest = item.split(":")
        extra = {k: f(v) for (k, f), v in zip((("tp", float), ("gate", float), ("loss", str)), rest)}
        out.append(Config(int(n), float(p), None if sd == "-" else float(sd), **extra))
    return out


def main() -> None:
    data, real, configs = Path(sys.argv[1]), Path(sys.argv[2]), parse(sys.argv[3])
    only = sys.argv[4].split(",") if len(sys.argv) > 4 else ["net", "exact", "real"]
    bundle = ModelBundle.load(None)
    depth, source = DepthEstimator(bundle), PoseNetSource(bundle)
    base = bundle.disp.metadata.baseline_m
    BASE[0] = base
    s = GeometricSettings()
    print(f"# configs: {', '.join(c.name for c in configs)}; depth baseline {base} m; runs: {only}", flush=True)
    for set_ in SETS:
        for seq in sorted((data / set_ / "sequences").iterdir()):
            images, cam, net, exact = load_synth(seq, depth, base)
            gt = np.asarray(read_kitti_poses(data / set_ / "poses" / f"{seq.name}.txt"))
            for kind, disps in (("net", net), ("exact", exact)):
                if kind in only:
                    run_drive(f"{set_}/{seq.name} {kind}", images, cam, disps, base, gt, source, configs, s)
    if "real" in only:
        files = sorted((real / "image_0").glob("*.png"))
        images = [read_image(f) for f in files]
        h, w = images[0].shape[:2]
        fx, cx, cy = REAL_CAMERA
        cam = Camera(fx, fx, cx, cy, w, h, "flags")
        gt = np.asarray(read_kitti_poses(real / "poses.txt"))
        disps = network_disparity("real_grey", images, depth)
        run_drive("real-grey net", images, cam, disps, base, gt, source, configs, s)


if __name__ == "__main__":
    main()
