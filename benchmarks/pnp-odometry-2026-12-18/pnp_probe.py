"""What the bundled DispNet's metric depth gives as odometry with geometry instead of the PoseNet.

A probe, not a product path. For each pair of consecutive frames: corners of frame t
(cv2.goodFeaturesToTrack) tracked into frame t+1 (pyramidal Lucas-Kanade, kept where the
backward track returns within 0.5 px), lifted to 3D with the DispNet's depth of frame t
(metres, the runtime's depth at the image's size), and the motion t -> t+1 from
cv2.solvePnPRansac (reprojection threshold 1 px) refined on its inliers (Levenberg-Marquardt).
Points beyond --max-depth are not used. Where PnP finds fewer than 30 inliers the PoseNet's
step of that pair is taken instead (counted). The chained camera poses are written in KITTI's
format per drive, then scored with ``undemon-eval pose --pred`` (the real CLI).

    python pnp_probe.py --model DIR --out OUT NAME=ROOT:DRIVES [...]   (ROOT: KITTI odometry layout)
"""

from __future__ import annotations

import argparse
import json
import subprocess
from pathlib import Path

import cv2
import numpy as np

from undemon.formats.calib import camera_from_odometry_calib
from undemon.formats.depth_png import read_depth_png
from undemon.runtime.bundle import ModelBundle
from undemon.runtime.depth import DepthEstimator
from undemon.runtime.motion import PoseNetSource
from undemon.runtime.transforms import invert_transform

MIN_INLIERS = 30


def track(a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Corners of grey image a [H, W] uint8 and where they are in b: two [N, 2] float32 arrays."""
    pts = cv2.goodFeaturesToTrack(a, maxCorners=600, qualityLevel=0.005, minDistance=4, blockSize=5)
    if pts is None:
        return np.zeros((0, 2), np.float32), np.zeros((0, 2), np.float32)
    lk = {"winSize": (15, 15), "maxLevel": 3, "criteria": (cv2.TERM_CRITERIA_EPS | cv2.TERM_CRITERIA_COUNT, 30, 0.01)}
    fwd, st1, _ = cv2.calcOpticalFlowPyrLK(a, b, pts, None, **lk)
    back, st2, _ = cv2.calcOpticalFlowPyrLK(b, a, fwd, None, **lk)
    good = (st1[:, 0] == 1) & (st2[:, 0] == 1) & (np.linalg.norm((back - pts)[:, 0], axis=1) < 0.5)
    return pts[good, 0], fwd[good, 0]


def pnp_step(depth: np.ndarray, K: np.ndarray, p0: np.ndarray, p1: np.ndarray, max_depth: float,
             edge_ratio: float) -> tuple[np.ndarray | None, int]:
    """T_{t -> t+1} [4, 4] (a point in frame t's camera to frame t+1's), or None; and the inlier count.

    Points whose depth varies by more than ``edge_ratio`` (max / min) within 5 x 5 pixels are left out
    (depth edges, where the DispNet's depth is least sure); 0: keep all."""
    h, w = depth.shape
    xi = np.clip(np.round(p0[:, 0]).astype(int), 0, w - 1)
    yi = np.clip(np.round(p0[:, 1]).astype(int), 0, h - 1)
    z = depth[yi, xi]
    ok = np.isfinite(z) & (z > 0.5) & (z < max_depth)
    if edge_ratio > 0:
        d = np.nan_to_num(depth.astype(np.float32), nan=1e3)
        kernel = np.ones((5, 5), np.uint8)
        spread = cv2.dilate(d, kernel) / np.maximum(cv2.erode(d, kernel), 1e-3)
        ok &= spread[yi, xi] < edge_ratio
    if ok.sum() < MIN_INLIERS:
        return None, int(ok.sum())
    x = (p0[ok, 0] - K[0, 2]) / K[0, 0] * z[ok]
    y = (p0[ok, 1] - K[1, 2]) / K[1, 1] * z[ok]
    obj = np.stack([x, y, z[ok]], axis=1).astype(np.float64)
    img = p1[ok].astype(np.float64)
    found, rvec, tvec, inl = cv2.solvePnPRansac(obj, img, K, None, iterationsCount=200, reprojectionError=1.0,
                                                confidence=0.999, flags=cv2.SOLVEPNP_EPNP)
    if not found or inl is None or len(inl) < MIN_INLIERS:
        return None, 0 if inl is None else len(inl)
    idx = inl[:, 0]
    rvec, tvec = cv2.solvePnPRefineLM(obj[idx], img[idx], K, None, rvec, tvec)
    T = np.eye(4)
    T[:3, :3] = cv2.Rodrigues(rvec)[0]
    T[:3, 3] = tvec[:, 0]
    return T, len(idx)


def drive(model: Path, root: Path, name: str, out: Path, max_depth: float, edge_ratio: float,
          gt_depth: bool = False, posenet_length: bool = False) -> dict:
    seq = root / "sequences" / name
    files = sorted((seq / "image_2").glob("*.png"))
    images = [cv2.imread(str(f)) for f in files]
    h, w = images[0].shape[:2]
    camera, _ = camera_from_odometry_calib(seq / "calib.txt", w, h)
    K = np.array([[camera.fx, 0, camera.cx], [0, camera.fy, camera.cy], [0, 0, 1]], dtype=np.float64)
    bundle = ModelBundle.load(model)
    depth_net, pose_net = DepthEstimator(bundle), PoseNetSource(bundle)
    grey = [cv2.cvtColor(im, cv2.COLOR_BGR2GRAY) for im in images]
    prepared = [pose_net.prepare(cv2.cvtColor(im, cv2.COLOR_BGR2RGB)) for im in images]
    poses, fallbacks, inliers = [np.eye(4)], 0, []
    for t in range(len(images) - 1):
        depth = (read_depth_png(seq / "depth_2" / f"{files[t].stem}.png") if gt_depth
                 else depth_net(images[t], camera, order="bgr").depth_m)
        p0, p1 = track(grey[t], grey[t + 1])
        T, n = pnp_step(depth, K, p0, p1, max_depth, edge_ratio) if len(p0) >= MIN_INLIERS else (None, len(p0))
        inliers.append(n)
        if T is None or posenet_length:  # the PoseNet's step, from the window whose target is t+1 (at the end: t)
            start = min(t, len(images) - pose_net.snippet)
            rel = pose_net.relative_poses(prepared[start:start + pose_net.snippet])  # T_{target -> each source}
            net = invert_transform(rel[0]) if start == t else rel[1]  # T_{t -> t+1}, as PnP gives
            if T is None:
                fallbacks += 1
                T = net
            else:  # PnP's rotation and direction, the PoseNet's step length
                T = T.copy()
                T[:3, 3] *= np.linalg.norm(net[:3, 3]) / max(np.linalg.norm(T[:3, 3]), 1e-9)
        poses.append(poses[-1] @ invert_transform(T))          # camera t+1 in the first camera's frame
    out.mkdir(parents=True, exist_ok=True)
    pred = out / f"{root.name}_{name}.txt"
    np.savetxt(pred, np.stack([p[:3, :].reshape(-1) for p in poses]), fmt="%.9e")
    js = out / f"{root.name}_{name}.json"
    subprocess.run(["undemon-eval", "pose", "--gt", str(root / "poses" / f"{name}.txt"), "--pred", str(pred),
                    "--snippet", "3", "--json", str(js)], check=True, capture_output=True, text=True)
    m = json.loads(js.read_text())
    return {"t_err_pct": m["t_err_pct"], "ate_snippet_m": m["ate_snippet_m"], "step_corr": m["step_corr"],
            "length_ratio": m["length_ratio"], "fallbacks": fallbacks, "steps": len(images) - 1,
            "median_inliers": float(np.median(inliers))}


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--model", type=Path, default=None)
    ap.add_argument("--out", type=Path, required=True)
    ap.add_argument("--max-depth", type=float, default=40.0, help="metres")
    ap.add_argument("--edge-ratio", type=float, default=0.0,
                    help="leave out points whose depth varies by more than this (max / min) within 5 x 5 px; 0: keep all")
    ap.add_argument("--gt-depth", action="store_true",
                    help="the drives' exact depth (sequences/NN/depth_2) instead of the DispNet's: what PnP itself gives")
    ap.add_argument("--posenet-length", action="store_true",
                    help="keep PnP's rotation and the direction of its translation, with the PoseNet's step length")
    ap.add_argument("sets", nargs="+")
    a = ap.parse_args()
    pooled: list[float] = []
    print("set            drive  t_err %  ATE snip m  step r  length x  PoseNet steps  median inliers")
    for spec in a.sets:
        name, rest = spec.split("=", 1)
        root, drives = rest.rsplit(":", 1)
        rows = {d: drive(a.model, Path(root), d, a.out / name, a.max_depth, a.edge_ratio, a.gt_depth,
                          a.posenet_length) for d in drives.split(",")}
        for d, m in rows.items():
            te = "   n/a" if m["t_err_pct"] is None else f"{m['t_err_pct']:7.2f}"
            print(f"{name:14} {d:>5}  {te}  {m['ate_snippet_m']:10.4f}  {m['step_corr']:6.3f}  {m['length_ratio']:8.3f}"
                  f"  {m['fallbacks']:4d} of {m['steps']:3d}  {m['median_inliers']:6.0f}", flush=True)
            if m["t_err_pct"] is not None and name in ("heldout", "heldout-s1"):
                pooled.append(m["t_err_pct"])
        (a.out / f"{name}.json").write_text(json.dumps(rows, indent=1))
    if pooled:
        print(f"pooled (heldout, heldout-s1) mean t_err {np.mean(pooled):.2f}% over {len(pooled)} drives")


if __name__ == "__main__":
    main()
