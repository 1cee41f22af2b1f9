"""Test-time variants of the pose network's trajectory, scored against ground truth.

For each sequence the network is run once on every 3-frame window and once on the same window
mirrored left-right; the relative pose of each consecutive pair (k, k+1) is then taken as:

* ``plain``: T_{k->k+1} from the window centred at k (what ``undemon-infer odometry`` chains);
* ``fwd_bwd``: the mean of that and inv(T_{k+1->k}) from the window centred at k+1;
* ``flip``: the mean of the plain estimate and the mirrored window's, mirrored back
  (tx, ry, rz change sign under x -> -x);
* ``flip_fwd_bwd``: both means;
* ``flipc``, ``flipc_fwd_bwd``: the same, mirrored about the principal point (x -> 2 cx - x, cx from
  the sequence's calib.txt P2, in pixels of the images) instead of the image's centre.

Means are of pose vectors (tx, ty, tz metres; rx, ry, rz radians; small rotations). Each variant's
camera-to-world poses are written in KITTI's format to OUT/VARIANT/SEQ.txt for ``undemon-eval pose --pred``.

    python benchmarks/pose_test_time.py --model models/default --seq-dir DIR/sequences/00 --out OUT
"""

from __future__ import annotations

import argparse
from pathlib import Path

import cv2
import numpy as np

from undemon.runtime.bundle import ModelBundle
from undemon.runtime.motion import PoseNetSource
from undemon.runtime.transforms import invert_transform, pose_vec_to_mat

VARIANTS = ("plain", "fwd_bwd", "flip", "flip_fwd_bwd", "flipc", "flipc_fwd_bwd")
MIRROR = np.array([-1.0, 1.0, 1.0, 1.0, -1.0, -1.0])  # x -> -x on (tx, ty, tz, rx, ry, rz)


def mat_to_vec(t: np.ndarray) -> np.ndarray:
    """Pose vector [6] of a transform [4, 4] (R = Rz Ry Rx)."""
    r = t[:3, :3]
    ry = -np.arcsin(np.clip(r[2, 0], -1.0, 1.0))
    rx = np.arctan2(r[2, 1], r[2, 2])
    rz = np.arctan2(r[1, 0], r[0, 0])
    return np.concatenate([t[:3, 3], [rx, ry, rz]])


def mirror(image: np.ndarray, cx: float | None) -> np.ndarray:
    """The image mirrored left-right about its centre (cx None) or about column cx (pixels)."""
    if cx is None:
        return image[:, ::-1].copy()
    m = np.array([[-1.0, 0.0, 2.0 * cx], [0.0, 1.0, 0.0]])
    return cv2.warpAffine(image, m, (image.shape[1], image.shape[0]), flags=cv2.INTER_LINEAR,
                          borderMode=cv2.BORDER_REPLICATE)


def window_vectors(source: PoseNetSource, frames: list[np.ndarray], flip: bool, cx: float | None = None) -> np.ndarray:
    """[N-2, 2, 6] pose vectors (T_{k->k-1}, T_{k->k+1}) of the windows centred at k = 1..N-2."""
    prepared = [source.prepare(mirror(f, cx) if flip else f) for f in frames]
    out = []
    for k in range(1, len(frames) - 1):
        rel = source.relative_poses(prepared[k - 1:k + 2])
        vec = np.stack([mat_to_vec(m) for m in rel])
        out.append(vec * MIRROR if flip else vec)
    return np.asarray(out)


def pair_vectors(win: np.ndarray, fwd_bwd: bool) -> np.ndarray:
    """[N-1, 6] T_{k->k+1} for k = 0..N-2 from window vectors [N-2, 2, 6]."""
    n = win.shape[0] + 2
    fwd = {k: win[k - 1, 1] for k in range(1, n - 1)}  # from the window centred at k
    bwd = {k: mat_to_vec(invert_transform(pose_vec_to_mat(win[k, 0]))) for k in range(0, n - 2)}  # centred at k+1
    pairs = []
    for k in range(n - 1):
        options = ([fwd[k]] if k in fwd else []) + ([bwd[k]] if (fwd_bwd or k not in fwd) and k in bwd else [])
        pairs.append(np.mean(options, axis=0))
    return np.asarray(pairs)


def chain(pairs: np.ndarray) -> np.ndarray:
    """[N, 4, 4] camera-to-world poses, C_0 = I, C_{k+1} = C_k inv(T_{k->k+1})."""
    poses = [np.eye(4)]
    for v in pairs:
        poses.append(poses[-1] @ invert_transform(pose_vec_to_mat(v)))
    return np.asarray(poses)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--model", required=True)
    ap.add_argument("--seq-dir", required=True, type=Path)
    ap.add_argument("--out", required=True, type=Path)
    args = ap.parse_args()
    source = PoseNetSource(ModelBundle.load(args.model, need=("pose",)), order="bgr")
    files = sorted((args.seq_dir / "image_2").glob("*.png"))
    frames = [cv2.imread(str(f), cv2.IMREAD_COLOR) for f in files]
    p2 = next(line for line in (args.seq_dir / "calib.txt").read_text().splitlines() if line.startswith("P2:"))
    cx = float(p2.split()[3])
    plain = window_vectors(source, frames, False)
    mirrored = {"flip": window_vectors(source, frames, True), "flipc": window_vectors(source, frames, True, cx)}
    for name in VARIANTS:
        kind = name.split("_")[0]
        w = (plain + mirrored[kind]) / 2 if kind in mirrored else plain
        poses = chain(pair_vectors(w, fwd_bwd=name.endswith("fwd_bwd")))
        out = args.out / name / f"{args.seq_dir.name}.txt"
        out.parent.mkdir(parents=True, exist_ok=True)
        np.savetxt(out, poses[:, :3, :].reshape(len(poses), 12), fmt="%.9e")
        print(f"wrote {out}")


if __name__ == "__main__":
    main()
