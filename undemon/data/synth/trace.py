"""Exact ray casting of a street scene for a camera that only yaws (numpy, vectorised).

With rotations about the vertical axis only, every pixel of an image column shares the same
horizontal ray direction. So each column's 2-D ray is clipped against all prism footprints once
(Cyrus-Beck), and each pixel then only tests the few prisms its column enters: the hit is the
smallest camera depth z at which the ray is inside a footprint and between the prism's top and
bottom. Rays that hit nothing and point down meet the road plane; the rest see the sky.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from undemon.data.synth.scene import GROUND, SKY, Scene

__all__ = ["Hits", "trace", "yaw_of"]

_NEAR = 0.05  # metres


@dataclass
class Hits:
    """Per pixel [H, W]: camera depth (inf = sky), class, prism index (-1: road/sky), face.

    ``face``: 0..3 = side edge e of the footprint (corner e -> e+1), 4 = top, 5 = bottom,
    -1 = road or sky. World points are ``origin + depth * ray`` with ``ray`` = (dirs_x[col],
    yn[row], dirs_z[col]), the unnormalised world direction of camera depth 1.
    """

    depth: np.ndarray
    kind: np.ndarray
    obj: np.ndarray
    face: np.ndarray
    origin: np.ndarray   # [3] camera centre, world
    dirs: np.ndarray     # [W, 2] world (x, z) of each column's ray per unit depth
    yn: np.ndarray       # [H] normalised image y of each row (= world y per unit depth)

    def ray(self, flat_idx: np.ndarray) -> np.ndarray:
        """[n, 3] unnormalised world ray directions of the pixels ``flat_idx`` (row-major)."""
        r, c = np.divmod(flat_idx, self.dirs.shape[0])
        return np.stack([self.dirs[c, 0], self.yn[r], self.dirs[c, 1]], axis=1)

    def point(self, flat_idx: np.ndarray) -> np.ndarray:
        """[n, 3] world hit points of the pixels ``flat_idx`` (finite depth only)."""
        return self.origin[None, :] + self.depth.ravel()[flat_idx, None] * self.ray(flat_idx)


def yaw_of(pose: np.ndarray) -> float:
    """Heading (rad) of a camera-to-world pose; ValueError if it also pitches or rolls."""
    R = np.asarray(pose, dtype=np.float64)[:3, :3]
    if abs(R[1, 1] - 1.0) > 1e-9 or np.abs(R[1, [0, 2]]).max() > 1e-9 or np.abs(R[[0, 2], 1]).max() > 1e-9:
        raise ValueError("the synthetic renderer supports rotations about the vertical (y) axis only")
    return float(np.arctan2(R[0, 2], R[0, 0]))


def _visible(scene: Scene, origin: np.ndarray, dirs: np.ndarray) -> np.ndarray:
    """Indices of prisms whose footprint meets the horizontal view wedge (exact half-plane test)."""
    rel = scene.corners - origin[None, None, :]                       # [N, 4, 2]
    left, right = dirs[0], dirs[-1]
    # Inside the wedge: cross(left, p) >= 0 and cross(p, right) >= 0 (x right, z forward, seen from above).
    c_left = left[1] * rel[..., 0] - left[0] * rel[..., 1]
    c_right = rel[..., 1] * right[0] - rel[..., 0] * right[1]
    outside = (c_left < 0).all(axis=1) | (c_right < 0).all(axis=1)
    return np.nonzero(~outside)[0]


def _column_hits(scene: Scene, origin: np.ndarray, dirs: np.ndarray, yn_range: tuple[float, float], cam_y: float):
    """Per column [W, K]: z_in, z_out, prism index (-1 = none), entry edge; sorted by z_in."""
    idx = _visible(scene, origin, dirs)
    W = dirs.shape[0]
    if idx.size == 0:
        return np.full((W, 0), np.inf), np.full((W, 0), np.inf), np.full((W, 0), -1), np.full((W, 0), -1)
    n = scene.normals[idx]                                            # [M, 4, 2]
    num = np.einsum("mec,mec->em", n, scene.corners[idx] - origin)    # [4, M]
    z_in = np.full((W, idx.size), -np.inf)
    z_out = np.full((W, idx.size), np.inf)
    edge = np.zeros((W, idx.size), np.int64)
    blocked = np.zeros((W, idx.size), bool)
    with np.errstate(divide="ignore", invalid="ignore"):
        for e in range(4):
            den = dirs[:, 0, None] * n[None, :, e, 0] + dirs[:, 1, None] * n[None, :, e, 1]   # [W, M]
            t = num[e][None, :] / den
            enter = (den < 0) & (t > z_in)
            z_in = np.where(enter, t, z_in)
            edge = np.where(enter, e, edge)
            z_out = np.where(den > 0, np.minimum(z_out, t), z_out)
            blocked |= (den == 0) & (num[e][None, :] < 0)
    valid = (z_out > np.maximum(z_in, _NEAR)) & ~blocked & (z_in > -np.inf)
    z_in = np.where(valid, np.maximum(z_in, _NEAR), np.inf)
    count = valid.sum(axis=1)
    kmax = int(count.max())
    order = np.argsort(z_in, axis=1, kind="stable")[:, :kmax]
    z_in = np.take_along_axis(z_in, order, axis=1)
    z_out = np.take_along_axis(z_out, order, axis=1)
    edge = np.take_along_axis(edge, order, axis=1)
    obj = idx[order]
    valid = np.isfinite(z_in)
    # A prism that the whole column meets on its side (top row above its top, bottom row on or
    # under it) hides everything behind it: drop the later candidates of that column.
    top, bottom = scene.y_top[obj], scene.y_bottom[obj]
    covers = valid & (cam_y + z_in * yn_range[0] >= top) & (
        (bottom >= scene.ground_y - 1e-9) | (cam_y + z_in * yn_range[1] <= bottom))
    first = np.where(covers.any(axis=1), covers.argmax(axis=1), kmax)
    valid &= np.arange(kmax)[None, :] <= first[:, None]
    return np.where(valid, z_in, np.inf), z_out, np.where(valid, obj, -1), edge


def trace(scene: Scene, pose: np.ndarray, fx: float, fy: float, cx: float, cy: float,
          xs: np.ndarray, ys: np.ndarray) -> Hits:
    """Cast the rays through pixel coordinates ``xs`` [W] (columns) x ``ys`` [H] (rows).

    ``pose`` is the camera-to-world 4x4 of the camera (yaw only). Depths are camera z, metres.
    """
    psi = yaw_of(pose)
    C = np.asarray(pose, dtype=np.float64)[:3, 3].copy()
    c, s = np.cos(psi), np.sin(psi)
    xn = (np.asarray(xs, np.float64) - cx) / fx
    yn = (np.asarray(ys, np.float64) - cy) / fy
    dirs = np.stack([c * xn + s, -s * xn + c], axis=1)
    z_in, z_out, obj, edge = _column_hits(scene, np.array([C[0], C[2]]), dirs, (yn.min(), yn.max()), C[1])
    H, W = yn.size, xn.size
    inv = (1.0 / np.where(np.abs(yn) < 1e-12, 1e-12, yn))[:, None]       # [H, 1]
    best = np.full((H, W), np.inf)
    best_k = np.full((H, W), -1, np.int16)
    top_hit = np.zeros((H, W), bool)
    down = (yn > 0)[:, None]
    for k in range(z_in.shape[1]):
        cols = np.nonzero(obj[:, k] >= 0)[0]
        if cols.size == 0:
            continue
        sl = slice(int(cols[0]), int(cols[-1]) + 1)   # contiguous range; columns without a candidate have z_in = inf
        o = np.maximum(obj[sl, k], 0)
        t1 = (scene.y_top[o] - C[1])[None, :] * inv
        t2 = (scene.y_bottom[o] - C[1])[None, :] * inv
        lo = np.minimum(t1, t2)
        zin = z_in[sl, k][None, :]
        zs = np.maximum(zin, lo)
        view = best[:, sl]
        hit = (zs <= np.minimum(z_out[sl, k][None, :], np.maximum(t1, t2))) & (zs < view)
        np.copyto(view, zs, where=hit)
        np.copyto(best_k[:, sl], np.int16(k), where=hit)
        np.copyto(top_hit[:, sl], lo > zin, where=hit)
    cols_all = np.broadcast_to(np.arange(W)[None, :], (H, W))
    kk = np.maximum(best_k, 0)
    best_obj = np.where(best_k >= 0, obj[cols_all, kk], -1) if obj.shape[1] else np.full((H, W), -1)
    edge_map = edge[cols_all, kk] if obj.shape[1] else np.zeros((H, W), np.int64)
    best_face = np.where(best_k >= 0, np.where(top_hit, np.where(down, 4, 5), edge_map), -1).astype(np.int8)
    has = best_obj >= 0
    kind = np.where(has, scene.kind[np.maximum(best_obj, 0)], SKY).astype(np.int16)
    z_ground = np.broadcast_to(np.where(down, (scene.ground_y - C[1]) * inv, np.inf), (H, W))
    on_ground = ~has & np.isfinite(z_ground)
    depth = np.where(has, best, z_ground)
    kind[on_ground] = GROUND
    return Hits(depth=depth, kind=kind, obj=best_obj, face=best_face, origin=C, dirs=dirs, yn=yn)
